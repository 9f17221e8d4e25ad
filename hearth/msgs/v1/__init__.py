"""Generated protobuf modules for package hearth.v1 (see hearth/msgs/generate.py)."""
