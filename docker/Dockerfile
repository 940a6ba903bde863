# NARRATE on Debian bookworm: the same bootstrap and build as `make test` / `make demo`.
#   docker build -f docker/Dockerfile -t narrate .
#   docker run --rm --init narrate               # the multi-process Stack demo (narrate launch)
#   docker compose -f docker/compose.yaml up --build --abort-on-container-exit --exit-code-from sim
#                                                # the same demo, one container per participant
# --init gives the container a PID 1 that reaps; the launcher stops its own nodes on SIGINT/SIGTERM.
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/narrate
COPY . .
RUN ./bootstrap.sh && make build && rm -rf /var/lib/apt/lists/*
ENV PATH=/opt/narrate/build/components:$PATH
# The commit narrate bench records (the image has no .git):
#   docker build --build-arg NARRATE_COMMIT=$(git describe --always --dirty --abbrev=12) ...
ARG NARRATE_COMMIT=unknown
ENV NARRATE_COMMIT=$NARRATE_COMMIT
CMD ["narrate", "launch", "components/launch/stack.yaml"]
