"""Reading (and, for glTF, writing) character assets: EMBR configuration XML,
glTF 2.0 avatars and BVH poses and clips. Offline conversion lives here; the
runtime samples only the arrays these produce."""
