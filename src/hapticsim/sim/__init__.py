"""MuJoCo plants: load a scene, step it, read named sensors by precomputed index."""
