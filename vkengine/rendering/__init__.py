"""The scene renderer: GPU copies of a scene's meshes, textures and per-frame data."""
