# A frame in its parent: translation (m) and rotation.
Vector3 translation
Quaternion rotation
