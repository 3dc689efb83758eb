"""The model of one scene: its particles (structure of arrays) and the terms it needs.

``build_model(scene)`` reads the scene once and decides which physical terms the run
evaluates ("model only what a scene requires"):

- no tracer -> no transport; ``Du = 0`` -> concentrations carried unchanged, no diffusion sum;
- a flat bed -> no bottom particles and no bed-slope term;
- ``n = 0`` everywhere -> no friction term.

``Model.terms`` lists what was chosen; every output file records it. The kernels are
called through this module's globals (``bed_at_particles`` etc.), one call per term.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..scenario import evaluate
from ..sph.bed import BED_FORMS, BED_POINT, add_bed_slope
from ..sph.integrate import drift, kick, kick_with_friction, stable_dt
from ..sph.kernels import laplacian_moment, lattice_sum
from ..sph.line.bottom import bed_at_particles, bed_line
from ..sph.line.bottom import cell_means as line_cell_means
from ..sph.plane.bottom import bed_at_particles as bed_at_particles_plane
from ..sph.plane.bottom import bed_plane
from ..sph.plane.bottom import cell_means as plane_cell_means
from ..sph.neighbours import make_cells, resize_cells
from ..sph.momentum import NO_DISSIPATION, RIEMANN, VISCOSITY
from ..sph.rates import pair_pass
from ..sph.state import FLUID, INACTIVE
from .diffusion import Diffusion, explicit_step_note
from .initial import bed_elevation, initial_tracer, initial_water, interior_reference_density
from .initial import tracer_mass_lost
from .particles import Particles
from .walls import fluid_mask, off_lattice_note, scene_walls

TERM_DENSITY = "density_summation_variable_h"
TERM_PRESSURE = "pressure_variational"
TERM_VISCOSITY = "artificial_viscosity"
TERM_RIEMANN = "riemann_pair_dissipation"
TERM_BED = "bed_slope_bottom_particles"
TERM_FRICTION = "manning_friction_semi_implicit"
TERM_ADVECTION = "tracer_advection"
TERM_DIFFUSION = "tracer_diffusion"
TERM_WALLS = "wall_mirror_particles"
TERM_OPEN = "open_boundaries_riemann"
#: relative difference between the declared and the carried initial solute mass above
#: which the run warns (a tracer region narrower than dx can fall between particles)
TRACER_MASS_TOLERANCE = 0.01
#: width of the neighbour cells in units of the initial smoothing length: a pair loop scans
#: the rows of cells that overlap the box around a particle, so narrower cells scan fewer
#: particles out of reach (case 6 at dx = 0.05 m, one thread: the pair pass 30.6 -> 28.5 ms
#: from 2 h0 to h0; 0.5 h0 no better: more rows and a wider reach dilation)
CELL_WIDTH = 1.0


@dataclass
class Model:
    """Particles plus the static description of the terms a scene needs."""

    scene: object
    p: Particles
    g: float
    rho_w: float
    dx0: float
    eta_visc: float
    tracer_names: list
    tracer_du: np.ndarray
    use_viscosity: bool
    use_bed: bool
    use_friction: bool
    friction_n_const: float
    bottom: object
    walls: object
    cells: object
    newton_tol: float
    newton_max_iter: int = 50
    diffusion: object = None
    lattice_sum: float = 1.0
    terms: list = field(default_factory=list)
    open: object = None
    next_id: int = 0
    n_inactive: int = 0
    warnings: list = field(default_factory=list)     # about the initial state, for run.json
    #: the pair dissipation, ``sph.momentum`` NO_DISSIPATION / VISCOSITY / RIEMANN
    dissipation: int = VISCOSITY
    #: ``sph.bed.BED_FORMS[numerics.well_balanced]``
    bed_form: int = BED_POINT
    newton_iterations: int = 0
    wall_reflections: int = 0
    speed_scale: float = 0.0      # the fastest wave the initial state can make (speed_scale)
    rho0_from_lattice: int = 0    # particles whose rho0 is their lattice sum at h0 (initial.py)

    # ---- derived quantities -------------------------------------------------
    @property
    def ndim(self):
        return self.scene.ndim

    def fluid(self):
        """Boolean mask of the fluid particles among the active ones."""
        return self.p.kind[: self.p.n] == FLUID

    def solute_mass(self):
        """Solute mass of each tracer in the domain, sum_i m_i C_i / rho_w over the fluid
        (kg per metre of width in 1D)."""
        n = self.p.n
        f = self.fluid()
        return (self.p.conc[:, :n][:, f] * self.p.m[:n][f]).sum(axis=1) / self.rho_w

    def water_volume(self):
        n = self.p.n
        return float(self.p.m[:n][self.fluid()].sum() / self.rho_w)

    # ---- particle storage: keep capacity, compact when needed ---------------------
    @property
    def capacity(self):
        return self.p.capacity

    def _grow(self, new_cap):
        self.p.resize(new_cap)
        self.cells = resize_cells(self.cells, new_cap)
        self.diffusion.grow(new_cap)

    def ensure_room(self, k=1):
        """Room for k more active particles plus the ghosts of the walls."""
        per = self.walls.ghosts_per_particle
        need = self.p.n + k + max(64, self.p.n * per)
        if need > self.capacity:
            self.compact()
            need = self.p.n + k + max(64, self.p.n * per)
            if need > self.capacity:
                self._grow(int(1.5 * need))

    def new_id(self):
        self.next_id += 1
        return self.next_id - 1

    def add_particle(self, x, v, rho, conc, kind):
        """Append an active particle (a buffer particle: mass rho dx0, h = h0)."""
        self.ensure_room(1)
        p = self.p
        i = p.n
        p.n += 1
        p.kind[i] = kind
        p.x[i] = x
        p.v[i] = v
        p.rho[i] = rho
        p.rho0[i] = rho
        p.m[i] = rho * self.dx0 ** self.ndim
        p.h0[i] = self.scene.numerics.h_factor * self.dx0
        p.h[i] = p.h0[i]
        p.h_cap[i] = self.scene.numerics.h_max_factor * p.h0[i]
        p.h_floor[i] = self.scene.numerics.h_min_factor * p.h0[i]
        p.reach[i] = 2.0 * p.h_cap[i]
        p.beta[i] = 1.0
        p.conc[:, i] = conc
        p.dcdt[:, i] = 0.0
        p.drho[i] = 0.0
        p.acc[i] = 0.0
        p.ids[i] = -1
        if not np.isnan(self.friction_n_const):
            p.nman[i] = self.friction_n_const
        return i

    def deactivate(self, i):
        """Remove particle i from the run (mass 0; compacted away later)."""
        p = self.p
        p.kind[i] = INACTIVE
        p.m[i] = 0.0
        p.rho[i] = 1.0
        p.v[i] = 0.0
        self.n_inactive += 1

    def compact(self):
        """Drop inactive particles, keeping the order of the others."""
        p = self.p
        n = p.n
        keep = np.nonzero(p.kind[:n] != INACTIVE)[0]
        if keep.size == n:
            return
        p.take(keep)
        self.n_inactive = 0

    def compact_if_needed(self):
        if self.n_inactive > max(16, self.p.n // 10):
            self.compact()

    def n_fluid(self):
        return int(np.count_nonzero(self.p.kind[: self.p.n] == FLUID))

    # ---- the state at new positions -----------------------------------------
    def update(self):
        """Density, h, beta, bed values and all rates at the current positions."""
        p = self.p
        n = p.n
        st, sc = p.state, p.scratch
        if self.walls:
            self.ensure_room(0)
            st, sc = p.state, p.scratch
            reflected, ng = self.walls.mirror(self)
            if ng < 0:
                raise RuntimeError("ghost particle storage exhausted")
            self.wall_reflections += reflected
            p.ng = ng
        if self.use_bed:
            (bed_at_particles if self.ndim == 1 else bed_at_particles_plane)(n, st, self.bottom)
        # a pair form of the bed is summed with the pressure (sph.momentum)
        bed_form = self.bed_form if self.use_bed else BED_POINT
        it = pair_pass(n, p.ng, st, sc, self.cells, self.g, self.rho_w, self.eta_visc,
                       self.dissipation, self.newton_tol, self.newton_max_iter, self.lattice_sum,
                       bed_form, self.walls.image_margin if self.walls else 0.0)
        self.newton_iterations = max(self.newton_iterations, it)
        if self.use_bed and self.bed_form == BED_POINT:
            add_bed_slope(n, st, sc.acc, self.g)
        self.diffusion.rates(self)

    def half_kick(self, dt):
        """v += dt/2 a (with implicit friction where the scene has any); C += dt/2 DC/Dt."""
        p = self.p
        n = p.n
        if self.use_friction:
            kick_with_friction(n, p.kind, p.v, p.acc, 0.5 * dt, self.g, p.nman, p.rho, self.rho_w)
        else:
            kick(n, p.kind, p.v, p.acc, 0.5 * dt)
        self.diffusion.kick(self, dt)

    def drift(self, dt):
        """x += dt v."""
        drift(self.p.n, self.p.x, self.p.v, dt, self.p.rho, self.p.drho)

    def stable_dt(self, cfl):
        """Paper eq. 34: min_i [C_CFL h_i / (sqrt(g d_i) + |v_i|), 0.125 h_i^2 / Du]."""
        p = self.p
        du = self.diffusion.step_du()
        return stable_dt(p.n, p.kind, p.h, p.rho, p.v, self.g, self.rho_w, cfl, du,
                         p.scratch.dt_i)


def _is_constant(values):
    return bool(np.all(values == values.flat[0]))


def _lattice(scene, dx):
    """Cell centres of the particle lattice (spacing dx) over the domain, as (x,) or (x, y)."""
    x_min, x_max = (float(v) for v in scene.domain.x)
    xl = x_min + (np.arange(int(round((x_max - x_min) / dx))) + 0.5) * dx
    if scene.ndim == 1:
        return xl, None
    y_min, y_max = (float(v) for v in scene.domain.y)
    yl = y_min + (np.arange(int(round((y_max - y_min) / dx))) + 0.5) * dx
    gx, gy = np.meshgrid(xl, yl)
    return gx.ravel(), gy.ravel()


def _centred(lo, hi, margin, d):
    """Points spaced d covering [lo - margin, hi + margin], symmetric about (lo + hi) / 2."""
    k = int(np.ceil((hi - lo + 2 * margin) / d / 2.0))
    return 0.5 * (lo + hi) + np.arange(-k, k + 1) * d


def _bottom(scene, h_b, dx_b):
    """Bottom particles over the domain and a margin: (sph bed bundle, bed values, n values)."""
    margin = 2.0 * h_b + 2 * dx_b
    # the well-balanced bed term takes each bottom particle's cell mean (line.bottom.cell_means)
    means = scene.numerics.well_balanced != "point"
    x_min, x_max = (float(v) for v in scene.domain.x)
    nbx = int(np.ceil((x_max - x_min + 2 * margin) / dx_b)) + 1
    xb = x_min - margin + np.arange(nbx) * dx_b
    if scene.ndim == 1:
        if means:
            b_bp = line_cell_means(lambda x: evaluate(scene.bed.elevation, x), xb, dx_b)
        else:
            b_bp = np.asarray(evaluate(scene.bed.elevation, xb), float) * np.ones(nbx)
        n_bp = np.asarray(evaluate(scene.bed.manning_n, xb), float) * np.ones(nbx)
        return bed_line(xb[0], dx_b, h_b, b_bp, n_bp), b_bp, n_bp
    # in a plane the lattice is centred on the domain, so a scene symmetric about its
    # centre lines sees a symmetric bed
    xb = _centred(x_min, x_max, margin, dx_b)
    yb = _centred(*(float(v) for v in scene.domain.y), margin, dx_b)
    gx, gy = np.meshgrid(xb, yb)
    if means:
        b_bp = plane_cell_means(lambda x, y: evaluate(scene.bed.elevation, x, y), gx, gy, dx_b)
    else:
        b_bp = np.asarray(evaluate(scene.bed.elevation, gx, gy), float) * np.ones(gx.shape)
    n_bp = np.asarray(evaluate(scene.bed.manning_n, gx, gy), float) * np.ones(gx.shape)
    return bed_plane(xb[0], yb[0], dx_b, h_b, b_bp, n_bp), b_bp, n_bp


def build_model(scene):
    """Place particles, evaluate bed and roughness, choose the terms, allocate storage."""
    num = scene.numerics
    phys = scene.physics
    dim = scene.ndim
    dx = float(num.dx)
    g = float(phys.g)
    rho_w = float(phys.rho_w)

    # Fluid particles at the centres of a lattice of spacing dx; only where there is water.
    xl, yl = _lattice(scene, dx)
    depth, vel, wet = initial_water(scene, xl, yl)
    wet = wet & (depth > 0.0) & fluid_mask(scene, xl, yl)
    d0 = depth[wet]
    n = int(wet.sum())
    if n == 0:
        from ..scenario import ScenarioError

        where = f"{scene.source}: " if scene.source else ""
        raise ScenarioError(
            f"{where}case {scene.name!r}: water: no particle has water (depth > 0 at the "
            f"centres of the dx = {dx:g} m lattice{', outside the walls' if scene.walls else ''}): "
            "give a region a positive depth, or a surface above the bed")

    # Bed and roughness: bottom particles only where they vary.
    dx_b = float(scene.dx_b)
    h_b = num.h_factor * dx_b
    bottom, b_bp, n_bp = _bottom(scene, h_b, dx_b)
    use_bed = not _is_constant(b_bp)
    n_const = float(n_bp.flat[0]) if _is_constant(n_bp) else None
    use_friction = not (n_const is not None and n_const == 0.0)

    names = list(scene.tracer.keys())
    notes = []                  # about the initial state (Model.warnings)
    du = np.array([float(scene.tracer[k].Du) for k in names], float)
    walls = scene_walls(scene)

    h0 = num.h_factor * dx
    n_open = sum(getattr(scene.domain, side) in ("inflow", "outflow") for side in ("left", "right"))
    across = 1 if dim == 1 else int(round(float(np.ptp(scene.domain.y)) / dx))
    cap = 2 * n + n * walls.ghosts_per_particle + 64 + 200 * n_open * across
    p = Particles(n, cap, dim, len(names))
    p.ids[:n] = np.arange(n)
    if dim == 1:
        p.x[:n] = xl[wet]
    else:
        p.x[:n, 0] = xl[wet]
        p.x[:n, 1] = yl[wet]
    p.v[:n] = vel[wet]
    p.m[:n] = rho_w * d0 * dx ** dim
    p.rho[:n] = rho_w * d0
    p.rho0[:n] = rho_w * d0
    p.h0[:n] = h0
    p.h[:n] = h0
    p.h_cap[:n] = num.h_max_factor * h0
    p.h_floor[:n] = num.h_min_factor * h0
    p.reach[:n] = 2.0 * p.h_cap[:n]
    for k, name in enumerate(names):
        p.conc[k, :n] = initial_tracer(scene, name, xl[wet], None if yl is None else yl[wet])
        lost = tracer_mass_lost(scene, name, xl[wet], None if yl is None else yl[wet], d0, dx)
        if abs(lost) > TRACER_MASS_TOLERANCE:
            notes.append(f"tracer {name}: the particles carry {100 * (1 - lost):.3g} % of "
                            f"the declared solute (values at their centres, dx = {dx:g} m): "
                            f"{'a region narrower than dx, or ' if lost > 0.5 else ''}edges "
                            "between particle centres; a smaller dx comes closer")
    if n_const is not None:
        p.nman[:] = n_const
    if not use_bed:
        p.b[:] = b_bp.flat[0]

    terms = [TERM_DENSITY, TERM_PRESSURE]
    dissipation = NO_DISSIPATION
    if num.artificial_viscosity:
        riemann = num.dissipation == "riemann"
        dissipation = RIEMANN if riemann else VISCOSITY
        terms.append(TERM_RIEMANN if riemann else TERM_VISCOSITY)
    if use_bed:
        terms.append(TERM_BED)
    if use_friction:
        terms.append(TERM_FRICTION)
    if names:
        terms.append(TERM_ADVECTION)
    for k, name in enumerate(names):
        if du[k] > 0.0:
            terms.append(f"{TERM_DIFFUSION}:{name}"
                         + (f":{num.diffusion}" if num.diffusion != "explicit" else ""))
    if walls:
        terms.append(TERM_WALLS)

    cw = CELL_WIDTH * h0
    pad = 2.0 * float(p.h_cap[:n].max()) + cw
    lo = [float(scene.domain.x[0]) - pad]
    hi = [float(scene.domain.x[1]) + pad]
    if dim == 2:
        lo.append(float(scene.domain.y[0]) - pad)
        hi.append(float(scene.domain.y[1]) + pad)
    shape = [int(np.ceil((b - a) / cw)) + 1 for a, b in zip(lo, hi)]
    cells = make_cells(lo, cw, shape, cap)
    model = Model(
        scene=scene, p=p, g=g, rho_w=rho_w, dx0=dx, eta_visc=0.01 * dx, tracer_names=names,
        tracer_du=du, use_viscosity=bool(num.artificial_viscosity), use_bed=use_bed,
        use_friction=use_friction, friction_n_const=n_const if n_const is not None else np.nan,
        bottom=bottom, walls=walls, cells=cells,
        newton_tol=float(num.newton_tol), terms=terms,
        # the SPH Laplacian on the lattice diffuses as if Du were M Du (kernels.laplacian_moment)
        diffusion=Diffusion(num.diffusion, du / laplacian_moment(float(num.h_factor), dim), cap),
        lattice_sum=lattice_sum(float(num.h_factor), dim), dissipation=dissipation,
        bed_form=BED_FORMS[num.well_balanced],
    )
    model.next_id = n
    model.warnings = notes
    from .openbc import OpenBoundaries

    model.open = OpenBoundaries(model, scene)
    if model.open:
        model.open.initial_buffers(model)
        terms.append(TERM_OPEN)
    if use_bed:
        # Lake at rest as the bed is seen by the particles: where a region gives the free
        # surface, set the depth from the bed the solver interpolates, not the formula's.
        (bed_at_particles if dim == 1 else bed_at_particles_plane)(p.n, p.state, bottom)
        if n_const is not None:
            p.nman[:] = n_const
    b0 = bed_elevation(scene, xl[wet], None if yl is None else yl[wet])
    model.rho0_from_lattice = interior_reference_density(model, d0, np.broadcast_to(b0, d0.shape))
    model.speed_scale = speed_scale(model)
    for note in (explicit_step_note(model, float(num.cfl)),
                 off_lattice_note(scene, dx, not np.any(vel[wet]))):
        if note:
            model.warnings.append(note)
    return model


def speed_scale(model):
    """An upper estimate of any speed the scene's water can reach (m/s): the largest
    initial |v| plus 2 sqrt(g (eta_max - b_min)), with eta_max the highest initial surface
    and b_min the lowest bed (on a flat bed Ritter's front speed 2 sqrt(g h0), the largest
    of the Riemann invariants; a fall adds to the depth). Open sections add their buffers'
    states as they come (``checks.first_too_fast``)."""
    p = model.p
    n = p.n
    f = model.fluid()
    if not f.any():
        return 0.0
    d = np.maximum(p.rho[:n][f] / model.rho_w, 0.0)
    speed = np.abs(p.v[:n][f]) if p.v.ndim == 1 else np.hypot(p.v[:n][f, 0], p.v[:n][f, 1])
    b = p.b[:n][f]
    b_min = float(b.min())
    bottom = getattr(model.bottom, "b", None)
    if bottom is not None and np.size(bottom):
        b_min = min(b_min, float(np.min(bottom)))
    fall = max(float((d + b).max()) - b_min, 0.0)
    return float(speed.max() + 2.0 * math.sqrt(model.g * fall))
