# A texture coordinate of a mesh marker.
float32 u
float32 v
