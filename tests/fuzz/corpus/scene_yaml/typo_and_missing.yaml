name: fuzz
scal: 2
meshes:
  - file: missing.obj
    textrue: t.png
