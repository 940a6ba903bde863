# A direction or a rate (m, m/s, N).
float64 x
float64 y
float64 z
