# One string.
string data
