"""Reading (and, for glTF, writing) character assets: EMBR configuration XML, glTF 2.0 avatars and
BVH poses and clips, with the safe XML and file readers every input goes through. Offline
conversion lives here; the runtime samples only the arrays these produce.

Layer 3 of 7: imports ``core`` and ``contracts``."""
