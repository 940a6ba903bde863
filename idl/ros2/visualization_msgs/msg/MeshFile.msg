# A mesh given as its file's bytes.
string filename
uint8[] data
