//! Parameters of a native DEM simulation, independent of the workflow schema
//! (`engine::native` translates a configuration point into these). SI units throughout.

use super::contact::damping::Damping;
use super::vec3::V3;

/// Contact law of one kind of contact (grain-grain or grain-wall): Hertz normal force with
/// damping, Mindlin tangential force with history and a Coulomb limit (LAMMPS
/// `pair_style granular hertz/material E e nu tangential mindlin NULL 1.0 mu damping ...`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Effective modulus E* [Pa]: F_n = (4/3) E* a delta, a = sqrt(R* delta).
    /// Two grains of one material: E / (2 (1 - nu^2)); a grain on a rigid wall: E / (1 - nu^2).
    pub e_star: f64,
    /// Mindlin stiffness coefficient 8 G* [Pa]: k_t = 8 G* a.
    /// Two grains: 2 E / ((2 - nu)(1 + nu)); a grain on a rigid wall: 4 E / ((2 - nu)(1 + nu)).
    pub kt_coeff: f64,
    /// Coulomb coefficient mu: |F_t| <= mu |F_n|.
    pub friction: f64,
    /// Normal damping law; the tangential damping coefficient equals the normal one
    /// (LAMMPS `tangential mindlin NULL 1.0 mu`: eta_t = 1.0 * eta_n).
    pub damping: Damping,
}

impl ContactLaw {
    /// Grain-grain law of a material (E, nu): E* = E / (2 (1 - nu^2)), 8 G* = 2E / ((2-nu)(1+nu)).
    pub fn pair(young: f64, poisson: f64, friction: f64, damping: Damping) -> Self {
        Self {
            e_star: young / (2.0 * (1.0 - poisson * poisson)),
            kt_coeff: 2.0 * young / ((2.0 - poisson) * (1.0 + poisson)),
            friction,
            damping,
        }
    }

    /// Grain on a rigid wall of infinite mass: E* = E / (1 - nu^2), 8 G* = 4E / ((2-nu)(1+nu))
    /// (only the grain deforms: 1/E* = (1 - nu^2)/E, 1/G* = (2 - nu)/G, G = E / (2(1+nu))).
    pub fn rigid_wall(young: f64, poisson: f64, friction: f64, damping: Damping) -> Self {
        Self {
            e_star: young / (1.0 - poisson * poisson),
            kt_coeff: 4.0 * young / ((2.0 - poisson) * (1.0 + poisson)),
            friction,
            damping,
        }
    }
}

/// Shape of the floor (see `config::Orientation`); heights in the container's own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Floor {
    /// Plane floor z = 0.
    Flat,
    /// Raised centre: flat cap of radius `cap` at z = `h`, then z(r) = h - (h/R)(r - cap).
    Up { h: f64, cap: f64 },
    /// Funnel: cap at z = 0, then z(r) = (h/R)(r - cap).
    Down { h: f64, cap: f64 },
}

/// The container: a vertical cylinder about the z axis, a floor and a lid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Container {
    /// Inner radius R [m].
    pub radius: f64,
    /// Lid height [m] (plane z = height facing down).
    pub height: f64,
    pub floor: Floor,
    /// Whether the side wall and lid exist (false for free two-body tests: floor only).
    pub side_and_lid: bool,
    /// Whether the floor exists.
    pub has_floor: bool,
}

impl Container {
    /// No walls at all (free particles).
    pub fn none() -> Self {
        Self {
            radius: f64::INFINITY,
            height: f64::INFINITY,
            floor: Floor::Flat,
            side_and_lid: false,
            has_floor: false,
        }
    }
    /// Only a plane floor at z = 0.
    pub fn floor_only() -> Self {
        Self {
            has_floor: true,
            ..Self::none()
        }
    }
    /// Height of the floor's highest point at rest.
    pub fn floor_top(&self) -> f64 {
        match self.floor {
            Floor::Flat => 0.0,
            Floor::Up { h, .. } => h,
            Floor::Down { h, cap } => h * (1.0 - cap / self.radius),
        }
    }
    /// The guards' escape test for a margin (see [`Escape`]).
    pub fn escape(&self, margin: f64) -> Escape {
        let inf = f64::INFINITY;
        Escape {
            container: *self,
            margin,
            rho2_max: if self.side_and_lid {
                (self.radius + margin).powi(2)
            } else {
                inf
            },
            z_max: if self.side_and_lid {
                self.height + margin
            } else {
                inf
            },
            z_floor: if self.has_floor {
                self.floor_top() - margin
            } else {
                -inf
            },
        }
    }
    /// Floor height z_f(r) at distance r from the axis.
    pub fn floor_at(&self, r: f64) -> f64 {
        match self.floor {
            Floor::Flat => 0.0,
            Floor::Up { h, cap } => {
                if r <= cap {
                    h
                } else {
                    h - h / self.radius * (r - cap)
                }
            }
            Floor::Down { h, cap } => {
                if r <= cap {
                    0.0
                } else {
                    h / self.radius * (r - cap)
                }
            }
        }
    }
}

/// Frame in which the sinusoidal drive acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// Static walls; gravity g_eff(t) = -g + A w^2 sin(w (t - t_s)) for t > t_s.
    Container,
    /// Walls (and the blade axle) move as z_w(t) = A sin(w (t - t_s)) for t > t_s under -g.
    Lab,
}

/// Vertical sinusoidal shaking that starts at `start` (the end of settling).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Gravity magnitude g [m/s^2] (acts along -z).
    pub gravity: f64,
    /// Amplitude A [m].
    pub amplitude: f64,
    /// Angular frequency w [rad/s].
    pub omega: f64,
    /// Time t_s when shaking starts [s].
    pub start: f64,
    pub frame: Frame,
}

impl Drive {
    /// No shaking, plain gravity g.
    pub fn gravity(g: f64) -> Self {
        Self {
            gravity: g,
            amplitude: 0.0,
            omega: 0.0,
            start: 0.0,
            frame: Frame::Container,
        }
    }

    fn phase(&self, t: f64) -> Option<f64> {
        (t > self.start && self.amplitude != 0.0).then_some(self.omega * (t - self.start))
    }

    /// z component of the acceleration field acting on grains at time t:
    /// container frame -g + A w^2 sin(w (t - t_s)); lab frame -g.
    pub fn g_eff(&self, t: f64) -> f64 {
        match (self.frame, self.phase(t)) {
            (Frame::Container, Some(p)) => {
                -self.gravity + self.amplitude * self.omega * self.omega * p.sin()
            }
            _ => -self.gravity,
        }
    }

    /// Wall displacement z_w(t) = A sin(w (t - t_s)) (lab frame; 0 in the container frame).
    pub fn wall_z(&self, t: f64) -> f64 {
        match (self.frame, self.phase(t)) {
            (Frame::Lab, Some(p)) => self.amplitude * p.sin(),
            _ => 0.0,
        }
    }

    /// Wall velocity dz_w/dt = A w cos(w (t - t_s)) (lab frame; 0 in the container frame).
    pub fn wall_vz(&self, t: f64) -> f64 {
        match (self.frame, self.phase(t)) {
            (Frame::Lab, Some(p)) => self.amplitude * self.omega * p.cos(),
            _ => 0.0,
        }
    }

    /// Displacement of the container relative to its rest position in the lab, as written
    /// to the series (`z_wall`): A sin(w (t - t_s)) in both frames.
    pub fn container_z(&self, t: f64) -> f64 {
        self.phase(t).map_or(0.0, |p| self.amplitude * p.sin())
    }
}

/// The blade: a rigid rectangular plate centred on the axis, rotating only about z.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BladeParams {
    /// Tip-to-tip span along its own x axis [m].
    pub length: f64,
    /// Thickness along its own y axis [m].
    pub thickness: f64,
    /// Vertical extent [m].
    pub height: f64,
    /// Height of its lower edge in the container frame [m].
    pub bottom: f64,
    /// Moment of inertia about z [kg m^2].
    pub inertia: f64,
    /// What grains touch: the box above or the decks' fused spheres.
    pub body: BladeBody,
}

impl BladeParams {
    /// Height of the blade's middle with the walls displaced by `z_off` [m].
    #[inline(always)]
    pub fn mid_height(&self, z_off: f64) -> f64 {
        self.bottom + z_off + 0.5 * self.height
    }

    /// Contact history slots per grain: one for the box, [`super::blade::SPHERE_SLOTS`] for spheres.
    pub fn slots(&self) -> usize {
        match self.body {
            BladeBody::Box => 1,
            BladeBody::Spheres(_) => super::blade::SPHERE_SLOTS,
        }
    }

    /// Sphere id slots per grain (the sphere each history slot belongs to): none for the box,
    /// [`super::blade::SPHERE_SLOTS`] for spheres.
    pub fn sphere_slots(&self) -> usize {
        match self.body {
            BladeBody::Box => 0,
            BladeBody::Spheres(_) => super::blade::SPHERE_SLOTS,
        }
    }
}

/// The body grains touch when they touch the blade.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BladeBody {
    /// A rigid rectangular box ([`super::blade::hit`]), with the wall contact law (R* = R_i,
    /// m* = m_i): the flat vane, a diagnostic since DEM 0.2.2 (`shaker report --validate
    /// --native-box-blade`; the engine's model up to 0.2.1).
    #[default]
    Box,
    /// The decks' row of fused spheres ([`super::blade::SphereRow`]), with the pair contact
    /// law: the engine's blade (`engine::native::dem_params`), the body LAMMPS and LIGGGHTS
    /// simulate, so that the engines compare (results/plati2020/validate_blade_spheres_64s).
    Spheres(super::blade::SphereRow),
}

/// Limits that stop a run (guard rails).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guards {
    /// Largest overlap allowed, as a fraction of the grain diameter.
    pub max_overlap_fraction: f64,
    /// How far outside the container a grain centre may go before the run stops [m]
    /// (measured beyond the side wall, below the floor and above the lid).
    pub escape_margin: f64,
}

impl Default for Guards {
    fn default() -> Self {
        Self {
            max_overlap_fraction: 0.05,
            escape_margin: 0.0,
        }
    }
}

/// The effective radius R* of a wall contact.
///
/// `Flat`: every wall is locally flat, R* = R_i (the engine's model, physics.md section 5).
/// `Lammps`: R* as LAMMPS's `fix wall/gran/region` computes it, R* = R_i c/(R_i + c) with
/// the curvature c its regions report: c = -2 R_c on the side cylinder (R_c its radius),
/// c = -2 rho on the cone's lateral face (rho: the distance of the contact point from the
/// axis; the ridge circle rho = r_cap), c = 0 (flat) on planes and the cone's cap. So
/// R* = 2 rho R_i/(2 rho - R_i) > R_i also on the raised cone floor, which is convex seen
/// from the grains (LAMMPS region_cylinder.cpp, region_cone.cpp, fix_wall_gran.cpp). A
/// diagnostic, to tell how much of a LAMMPS/native difference the walls' curvature makes
/// (`shaker report --validate --native-lammps-wall-curvature`); a face with 2 rho <= R_i, where
/// LAMMPS's R* would be negative, is taken flat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WallCurvature {
    #[default]
    Flat,
    Lammps,
}

/// The tangential history of contacts with the raised cone floor.
///
/// `Continuous` (the engine's model since DEM 0.2.2): one contact with the whole floor, a
/// single surface whose ridge is a convex edge, so the history of a grain rolling or sliding
/// over a seam is carried over it (and projected onto the new tangent plane by the Mindlin
/// law), as LAMMPS's cone region gives one contact (`iwall` 0) for its lateral face and caps
/// (region_cone.cpp `surface_exterior`). `PerPart` (the model up to 0.2.1, now a diagnostic,
/// `shaker report --validate --native-per-part-cone-history`): the cap, the ridge circle and
/// the slope are separate faces, each with its own history, so a grain crossing a seam starts
/// a fresh Mindlin spring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ConeHistory {
    PerPart,
    #[default]
    Continuous,
}

/// Everything a simulation needs besides the grains themselves.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Time step [s].
    pub dt: f64,
    /// Grain-grain contact law.
    pub pair: ContactLaw,
    /// Grain-wall (and grain-blade) contact law.
    pub wall: ContactLaw,
    /// Torque lever arm of wall contacts: R - `wall_lever_overlap` * delta. 0.5 = LIGGGHTS
    /// (contact point as for pairs), 0 = LAMMPS `fix wall/gran` (full radius). Pair contacts
    /// always use R_i - delta/2 (the contact point; conserves angular momentum exactly).
    pub wall_lever_overlap: f64,
    /// Curvature of the walls for the contact law ([`WallCurvature`]; `Flat` in every
    /// configuration, `Lammps` only as a diagnostic).
    pub wall_curvature: WallCurvature,
    /// History of cone floor contacts over the seams of its parts ([`ConeHistory`];
    /// `Continuous` in every configuration, `PerPart` only as a diagnostic).
    pub cone_history: ConeHistory,
    pub container: Container,
    pub drive: Drive,
    pub blade: Option<BladeParams>,
    /// Verlet skin [m]: lists hold pairs closer than 2 R_max + skin and are rebuilt when a grain
    /// has moved more than skin / 2 since the last build.
    pub skin: f64,
    /// Worker threads (results do not depend on it; at most one per
    /// [`super::sim::GRAINS_PER_THREAD`] grains are used).
    pub threads: usize,
    /// Re-sort the grains along the cell order of the pair-list grid at every list rebuild
    /// (memory locality; grain ids are kept, only the storage order changes).
    pub reorder: bool,
    pub guards: Guards,
}

/// Whether a grain centre (container frame) has left the container by more than a margin:
/// rho^2 > (R + margin)^2 or z > H + margin (with side wall and lid), or below the floor
/// z < z_f(rho) - margin (with a floor; z_f only evaluated below the floor's top). The
/// bounds are precomputed once per pass.
#[derive(Debug, Clone, Copy)]
pub struct Escape {
    container: Container,
    margin: f64,
    rho2_max: f64,
    z_max: f64,
    z_floor: f64,
}

impl Escape {
    #[inline(always)]
    pub fn escaped(&self, pc: V3) -> bool {
        let rho2 = pc[0] * pc[0] + pc[1] * pc[1];
        let out = (rho2 > self.rho2_max) | (pc[2] > self.z_max);
        out || (pc[2] < self.z_floor && pc[2] < self.container.floor_at(rho2.sqrt()) - self.margin)
    }
}
