"""Objects to touch: outlines, ground-truth contours, MuJoCo geometry and surface heights."""
