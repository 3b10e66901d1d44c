"""The vocabulary everything speaks: errors, numbers, conventions, quaternions and the compiled
inner loops, poses, skeletons, stored animation, characters and the motion description.

Layer 1 of 7 (``core`` → ``contracts`` → ``assets`` → ``output`` → ``plugin_system`` → ``engine``
→ ``cli``): imports nothing else of the kernel."""
