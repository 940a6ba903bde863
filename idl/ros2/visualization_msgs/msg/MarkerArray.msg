# Markers drawn together.
Marker[] markers
