"""What a performance becomes: pose tracks, cameras, the capsule figure, skinning and shading,
the renderer contract, the player loop and video files.

Layer 4 of 7: imports ``core``, ``contracts`` and ``assets``."""
