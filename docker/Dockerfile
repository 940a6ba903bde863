# NARRATE on Debian bookworm: the same bootstrap and build as `make test` / `make demo`.
#   docker build -f docker/Dockerfile -t narrate .
#   docker run --rm narrate                # the demo
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/narrate
COPY . .
RUN ./bootstrap.sh && make build && rm -rf /var/lib/apt/lists/*
ENV PATH=/opt/narrate/build/components:$PATH
CMD ["narrate", "mpc", "demo"]
