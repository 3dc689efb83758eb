"""The walls of a scene, by dimension: mirror points at the ends of a channel, mirror
images across the sides of a box (``sph.line.walls``, ``sph.plane.walls``)."""
import numpy as np

from ..sph.line import walls as line_walls
from ..sph.plane import walls as plane_walls


class ChannelWalls:
    """Walls at x_min and/or x_max of a channel; a particle within ``reach_i`` of a wall
    (twice its cap on h) is mirrored."""

    def __init__(self, scene):
        x_min, x_max = (float(v) for v in scene.domain.x)
        walls = []
        if scene.domain.left == "wall":
            walls.append((x_min, 1.0))
        if scene.domain.right == "wall":
            walls.append((x_max, -1.0))
        self.wall_x = np.array([w[0] for w in walls], float)
        self.wall_normal = np.array([w[1] for w in walls], float)
        self.ghosts_per_particle = len(walls)

    def __bool__(self):
        return self.wall_x.size > 0

    def mirror(self, model):
        p = model.p
        return line_walls.mirror_walls(p.n, p.state, p.scratch, self.wall_x, self.wall_normal)


class BoxWalls:
    """Wall sides of a box (x0, x1, y0, y1); a particle within twice the largest smoothing
    length (with a margin for its growth within the step) of a side is mirrored, and
    across both sides near a corner."""

    MARGIN = 1.5

    def __init__(self, scene):
        d = scene.domain
        self.box = (float(d.x[0]), float(d.x[1]), float(d.y[0]), float(d.y[1]))
        self.flags = np.array([d.left == "wall", d.right == "wall", d.south == "wall",
                               d.north == "wall"], np.bool_)
        self.ghosts_per_particle = 3

    def __bool__(self):
        return bool(self.flags.any())

    def mirror(self, model):
        p = model.p
        n = p.n
        h = p.h[:n]
        reach = 2.0 * float(min(self.MARGIN * h.max(), p.h_cap[:n].max()))
        return plane_walls.mirror_walls(n, p.state, p.scratch, self.box, self.flags, reach)


def scene_walls(scene):
    return ChannelWalls(scene) if scene.ndim == 1 else BoxWalls(scene)
