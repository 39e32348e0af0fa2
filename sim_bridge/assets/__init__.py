"""Data the simulated home needs, made at run time (textures, meshes) rather than committed."""
