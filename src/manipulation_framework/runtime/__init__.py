"""What a process needs of the machine it runs on: the disk cache (`cache`), native code compiled and
loaded once per machine (`native`), forked worker pools (`forked`), memory settings (`memory`), and mesh
files read and cached (`meshes`). Above `model/` (it raises the core's errors), below every layer that
computes."""
