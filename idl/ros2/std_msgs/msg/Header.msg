# Stamp and coordinate frame of a sample.
builtin_interfaces/Time stamp
string frame_id
