//! Grain state as structure-of-arrays: one array per quantity (positions, velocities, spins,
//! forces, torques, radii, masses), indexed by grain; grain ids are kept separately so that
//! grains can be reordered without changing what is written out.

use super::params::{BladeParams, Container};
use super::team::{self, Disjoint, Team};
use super::vec3::V3;
use rand::seq::SliceRandom;
use rand::Rng;
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Moment of inertia factor of a solid sphere: I = 0.4 m R^2 (as LAMMPS `fix nve/sphere`).
pub const INERTIA_SPHERE: f64 = 0.4;

/// The grains.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct State {
    /// Ids written to dumps (1-based, as LAMMPS).
    pub id: Vec<u64>,
    pub x: Vec<V3>,
    pub v: Vec<V3>,
    /// Angular velocity [rad/s].
    pub omega: Vec<V3>,
    pub f: Vec<V3>,
    pub torque: Vec<V3>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
}

/// The arrays' blocks of `width` values per grain in the order `perm` (`perm[new] = old`),
/// built in `buf`, which then takes v's place (v's old allocation becoming the buffer, so that
/// a re-sort with kept buffers of the same length allocates and clears nothing). The members of
/// `team` each write one range of the new order (`buf[new] = v[perm[new]]`: a pure gather,
/// the same values for any team).
pub fn permute<T: Copy + Default + Send + Sync>(
    team: &Team,
    v: &mut Vec<T>,
    perm: &[u32],
    width: usize,
    buf: &mut Vec<T>,
) {
    assert_eq!(
        perm.len() * width,
        v.len(),
        "a per-grain array of another length"
    );
    buf.resize(v.len(), T::default());
    let (src, out, members) = (&v[..], Disjoint::new(buf), team.threads());
    team.run(&|m| {
        let (lo, hi) = team::share(perm.len(), 1, members, m);
        // SAFETY: the members' ranges of new indices, and so of `buf`, are disjoint.
        let dst = unsafe { out.range(lo * width, hi * width) };
        if width == 1 {
            for (d, &o) in dst.iter_mut().zip(&perm[lo..hi]) {
                *d = src[o as usize];
            }
        } else {
            for (d, &o) in dst.chunks_exact_mut(width).zip(&perm[lo..hi]) {
                let o = o as usize * width;
                d.copy_from_slice(&src[o..o + width]);
            }
        }
    });
    std::mem::swap(v, buf);
}

/// Buffers of [`permute`], one per element type of the per-grain arrays and one per history
/// (kept between re-sorts: [`State::permute`]'s, and the engine's histories, flags, masks and
/// blade slots).
#[derive(Debug, Clone, Default)]
pub struct PermuteBuffers {
    pub v3: Vec<V3>,
    /// For the arrays of several slots per grain (wall and blade histories), so that each
    /// buffer keeps the length of its arrays (a buffer swapped with an array of another length
    /// is resized, and cleared where it grows).
    pub wall_hist: Vec<V3>,
    pub blade_hist: Vec<V3>,
    pub f64: Vec<f64>,
    pub id: Vec<u64>,
    pub u16: Vec<u16>,
    pub u8: Vec<u8>,
}

impl State {
    /// Re-store the grains in the order `perm` (`perm[new] = old`): every per-grain array,
    /// ids with them (the physics unchanged).
    pub fn permute(&mut self, team: &Team, perm: &[u32], bufs: &mut PermuteBuffers) {
        for a in [
            &mut self.x,
            &mut self.v,
            &mut self.omega,
            &mut self.f,
            &mut self.torque,
        ] {
            permute(team, a, perm, 1, &mut bufs.v3);
        }
        permute(team, &mut self.radius, perm, 1, &mut bufs.f64);
        permute(team, &mut self.mass, perm, 1, &mut bufs.f64);
        permute(team, &mut self.id, perm, 1, &mut bufs.id);
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Turn every grain about the container's axis (z) by `angle` [rad]: positions,
    /// velocities and spins, x' = R_z(angle) x (the walls are symmetric about that axis, so the
    /// bed stays a bed of the same container).
    pub fn rotate_about_axis(&mut self, angle: f64) {
        let (s, c) = angle.sin_cos();
        let turn = |a: &mut V3| *a = [c * a[0] - s * a[1], s * a[0] + c * a[1], a[2]];
        for i in 0..self.len() {
            turn(&mut self.x[i]);
            turn(&mut self.v[i]);
            turn(&mut self.omega[i]);
        }
    }

    /// Remove the net linear momentum and the net angular momentum about the centre of mass,
    /// as LAMMPS `velocity ... mom yes rot yes` does: v -= v_cm, then v -= w x (r - r_cm) with
    /// I w = L (I the inertia tensor of the point masses about the centre of mass). A bed
    /// inserted with random velocities would otherwise start with a random collective rotation,
    /// the slowest mode of the system (the paper's tau_2).
    pub fn zero_momentum(&mut self) {
        let n = self.len();
        let m_tot: f64 = self.mass.iter().sum();
        if n < 2 || m_tot <= 0.0 {
            return;
        }
        let mut v_cm = [0.0; 3];
        let mut r_cm = [0.0; 3];
        for i in 0..n {
            for k in 0..3 {
                v_cm[k] += self.mass[i] * self.v[i][k] / m_tot;
                r_cm[k] += self.mass[i] * self.x[i][k] / m_tot;
            }
        }
        let mut l = nalgebra::Vector3::zeros();
        let mut inertia = nalgebra::Matrix3::zeros();
        for i in 0..n {
            for (vk, ck) in self.v[i].iter_mut().zip(&v_cm) {
                *vk -= ck;
            }
            let d = nalgebra::Vector3::new(
                self.x[i][0] - r_cm[0],
                self.x[i][1] - r_cm[1],
                self.x[i][2] - r_cm[2],
            );
            let v = nalgebra::Vector3::from(self.v[i]);
            l += self.mass[i] * d.cross(&v);
            inertia += self.mass[i]
                * (nalgebra::Matrix3::identity() * d.norm_squared() - d * d.transpose());
        }
        let Some(inv) = inertia.try_inverse() else {
            return;
        };
        let w = inv * l;
        for i in 0..n {
            let d = nalgebra::Vector3::new(
                self.x[i][0] - r_cm[0],
                self.x[i][1] - r_cm[1],
                self.x[i][2] - r_cm[2],
            );
            let dv = w.cross(&d);
            for (vk, dk) in self.v[i].iter_mut().zip(dv.iter()) {
                *vk -= dk;
            }
        }
    }

    /// Add one grain (id = index + 1) at rest.
    pub fn push(&mut self, x: V3, v: V3, omega: V3, radius: f64, density: f64) {
        self.id.push(self.x.len() as u64 + 1);
        self.x.push(x);
        self.v.push(v);
        self.omega.push(omega);
        self.f.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.radius.push(radius);
        self.mass
            .push(density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3));
    }

    /// Kinetic energy of the grains relative to a frame moving with velocity `wall_vz` along z
    /// [J]: `sum_i (1/2) m_i |v_i - v_w e_z|^2 + (1/2) (2/5) m_i r_i^2 |w_i|^2` (solid spheres,
    /// [`INERTIA_SPHERE`]); `wall_vz = 0` gives the kinetic energy in the frame of the state.
    pub fn kinetic_energy(&self, wall_vz: f64) -> f64 {
        (0..self.len())
            .map(|i| {
                let [vx, vy, vz] = self.v[i];
                let w = self.omega[i];
                let m = self.mass[i];
                let r = self.radius[i];
                0.5 * m * (vx * vx + vy * vy + (vz - wall_vz).powi(2))
                    + 0.5 * INERTIA_SPHERE * m * r * r * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
            })
            .sum()
    }

    /// Largest radius (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }

    /// N grains of radius `radius` on a random subset (seeded) of the sites of a simple
    /// cubic lattice of spacing 1.05 d inside the container: r <= R - 0.6 d, z >= floor top + d,
    /// centres at least d below the lid, outside the blade's slot (enlarged by d). Grains never
    /// overlap each other or a wall. Each velocity component is uniform in
    /// [-`v_max`, `v_max`] (seeded; breaks the symmetry of the lattice), spins are zero.
    /// Fails when fewer sites than N fit.
    pub fn lattice_in_container(
        c: &Container,
        blade: Option<&BladeParams>,
        n: usize,
        radius: f64,
        density: f64,
        v_max: f64,
        seed: u64,
    ) -> Result<State, String> {
        let d = 2.0 * radius;
        let a = 1.05 * d;
        let r_ins = c.radius - 0.6 * d;
        let z0 = c.floor_top() + d;
        let z_max = c.height - d;
        let m = (r_ins / a).floor() as i64 + 1;
        let in_blade = |p: V3| {
            blade.is_some_and(|b| {
                p[0].abs() < b.length / 2.0 + d
                    && p[1].abs() < b.thickness / 2.0 + d
                    && p[2] > b.bottom - d
                    && p[2] < b.bottom + b.height + d
            })
        };
        let mut sites = Vec::new();
        let mut layer = 0i64;
        while sites.len() < n + n / 3 + 1 {
            let z = z0 + layer as f64 * a;
            if z > z_max {
                break;
            }
            for i in -m..=m {
                for j in -m..=m {
                    let p = [(i as f64 + 0.5) * a, (j as f64 + 0.5) * a, z];
                    if p[0].hypot(p[1]) <= r_ins && !in_blade(p) {
                        sites.push(p);
                    }
                }
            }
            layer += 1;
        }
        if sites.len() < n {
            return Err(format!(
                "only {} insertion sites fit in the container (radius {} m, lid {} m) for {} grains of diameter {} m",
                sites.len(),
                c.radius,
                c.height,
                n,
                d
            ));
        }
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut idx: Vec<usize> = (0..sites.len()).collect();
        idx.shuffle(&mut rng);
        let mut chosen: Vec<usize> = idx[..n].to_vec();
        chosen.sort_unstable();
        let mut s = State::default();
        for k in chosen {
            let v = [0, 1, 2].map(|_| v_max * (2.0 * rng.random::<f64>() - 1.0));
            s.push(sites[k], v, [0.0; 3], radius, density);
        }
        Ok(s)
    }
}

#[cfg(test)]
mod momentum_tests {
    use super::*;

    #[test]
    fn zero_momentum_removes_net_momentum_and_spin_about_the_centre_of_mass() {
        let mut s = State::default();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for _ in 0..50 {
            let x = [
                rng.random::<f64>() * 0.02,
                rng.random::<f64>() * 0.02,
                rng.random::<f64>() * 0.01,
            ];
            let v = [
                rng.random::<f64>() - 0.3,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
            ];
            s.push(x, v, [0.0; 3], 2e-3, 7850.0);
        }
        s.zero_momentum();
        let m: f64 = s.mass.iter().sum();
        let (mut p, mut r_cm) = ([0.0f64; 3], [0.0f64; 3]);
        for i in 0..s.len() {
            for k in 0..3 {
                p[k] += s.mass[i] * s.v[i][k];
                r_cm[k] += s.mass[i] * s.x[i][k] / m;
            }
        }
        let mut l = [0.0f64; 3];
        for i in 0..s.len() {
            let d: Vec<f64> = (0..3).map(|k| s.x[i][k] - r_cm[k]).collect();
            let v = s.v[i];
            l[0] += s.mass[i] * (d[1] * v[2] - d[2] * v[1]);
            l[1] += s.mass[i] * (d[2] * v[0] - d[0] * v[2]);
            l[2] += s.mass[i] * (d[0] * v[1] - d[1] * v[0]);
        }
        let scale: f64 = s.mass.iter().zip(&s.v).map(|(m, v)| m * v[0].abs()).sum();
        assert!(p.iter().all(|c| c.abs() < 1e-14 * scale), "{p:?}");
        assert!(l.iter().all(|c| c.abs() < 1e-14 * scale * 0.02), "{l:?}");
    }
}

#[cfg(test)]
mod permute_tests {
    use super::*;

    /// The team's permutation is the gather `out[new] = v[perm[new]]` (blocks of `width`), for
    /// teams of one to three, with buffers of another length and kept ones.
    #[test]
    fn permute_gathers_every_block_for_any_team() {
        let n = 1001;
        let mut perm: Vec<u32> = (0..n as u32).collect();
        perm.shuffle(&mut Xoshiro256PlusPlus::seed_from_u64(5));
        for width in [1, 5] {
            let v0: Vec<u64> = (0..(n * width) as u64).map(|k| k * 7 + 1).collect();
            let want: Vec<u64> = perm
                .iter()
                .flat_map(|&o| v0[o as usize * width..(o as usize + 1) * width].to_vec())
                .collect();
            for threads in [1, 2, 3] {
                let team = Team::new(threads).expect("team");
                let mut buf = vec![0u64; 3];
                let mut v = v0.clone();
                permute(&team, &mut v, &perm, width, &mut buf);
                assert_eq!(v, want, "width {width}, {threads} threads");
                // back with the kept buffer: the inverse permutation
                let mut inv = vec![0u32; n];
                for (new, &old) in perm.iter().enumerate() {
                    inv[old as usize] = new as u32;
                }
                permute(&team, &mut v, &inv, width, &mut buf);
                assert_eq!(v, v0, "width {width}, {threads} threads, inverse");
            }
        }
    }
}
