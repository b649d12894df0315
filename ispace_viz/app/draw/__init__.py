"""What is drawn: the session's viser scope, meshes, field layers, rooms, cameras, walker nodes."""
