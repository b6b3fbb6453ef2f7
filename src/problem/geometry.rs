//! Rectangular domains: the fluid lattice, optional walls on each side (each with its own
//! prescribed velocity) and periodic axes. Every problem of the harness is such a box, so
//! the wall layouts of every wall model are built here once.

use crate::particles::{Fluid, Walls};

/// The sides of the box, in the order the paper's wall row walks round it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Bottom = 0,
    Right = 1,
    Top = 2,
    Left = 3,
}

/// A box [0, nx·Δx] × [0, ny·Δx] of fluid on the lattice ((i + ½)Δx, (j + ½)Δx).
#[derive(Clone, Debug)]
pub struct BoxGeometry {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    /// Prescribed velocity of the wall on each side (`Side as usize`); `None`: no wall.
    pub walls: [Option<[f64; 2]>; 4],
    /// Periodic along x, along y (period: the box side).
    pub periodic: [bool; 2],
}

impl BoxGeometry {
    /// A channel of `nx` particles across (along y) between a wall at y = 0 and one at
    /// y = nx·Δx moving at `top`, periodic along x over max(nx/2, 12) particles (at least
    /// the widest neighbourhood a variant may ask for: 3h at h = 3Δx, plus the skin).
    pub fn channel(nx: usize, dx: f64, top: [f64; 2]) -> Self {
        Self {
            nx: (nx / 2).max(12),
            ny: nx,
            dx,
            walls: [Some([0.0, 0.0]), None, Some(top), None],
            periodic: [true, false],
        }
    }

    /// Upper corner of the fluid region (the lower one is the origin).
    pub fn hi(&self) -> [f64; 2] {
        [self.nx as f64 * self.dx, self.ny as f64 * self.dx]
    }

    /// Periodic extents (period along each periodic axis).
    pub fn periods(&self) -> [Option<f64>; 2] {
        let hi = self.hi();
        [
            self.periodic[0].then_some(hi[0]),
            self.periodic[1].then_some(hi[1]),
        ]
    }

    pub fn has_walls(&self) -> bool {
        self.walls.iter().any(Option::is_some)
    }

    /// Fluid at rest on the lattice with ρ = ρ₀, ordered row by row.
    pub fn fluid(&self, rho0: f64) -> Fluid {
        let n = self.nx * self.ny;
        let mut f = Fluid {
            mass: rho0 * self.dx * self.dx,
            ..Default::default()
        };
        for j in 0..self.ny {
            for i in 0..self.nx {
                f.x.push((i as f64 + 0.5) * self.dx);
                f.y.push((j as f64 + 0.5) * self.dx);
            }
        }
        f.u = vec![0.0; n];
        f.v = vec![0.0; n];
        f.rho = vec![rho0; n];
        f.id = (0..n as u32).collect();
        f
    }

    /// Whether the turned lattice fits the box ([`Self::turned_fluid`]).
    pub fn turns(&self) -> bool {
        self.nx % 5 == 0 && self.ny % 5 == 0
    }

    /// Fluid at rest with ρ = ρ₀ on the lattice turned by θ = atan(3/4): the points
    /// (Δx/5)·(4i − 3j + 5/2, 3i + 4j + 5/2), wrapped into the box. Its spacing is Δx and it
    /// holds nx·ny particles, since 3, 4, 5 is a Pythagorean triple; it is periodic only if 5
    /// divides nx and ny (`None` otherwise). Its nearest neighbours lie 36.87° off the x and
    /// y axes.
    pub fn turned_fluid(&self, rho0: f64) -> Option<Fluid> {
        if !self.turns() {
            return None;
        }
        let (ax, ay) = (5 * self.nx as i64, 5 * self.ny as i64);
        // (i + 5/2)·Δx/5, wrapped into the box: the aligned lattice's offset of Δx/2.
        let at = |i: i64, n: i64| ((2 * i + 5) % (2 * n)) as f64 * self.dx / 10.0;
        let mut f = Fluid {
            mass: rho0 * self.dx * self.dx,
            ..Default::default()
        };
        // (a, b) = (4i − 3j, 3i + 4j) for integers i, j exactly when 25 | 4a + 3b.
        for b in 0..ay {
            for a in 0..ax {
                if (4 * a + 3 * b) % 25 == 0 {
                    f.x.push(at(a, ax));
                    f.y.push(at(b, ay));
                }
            }
        }
        let n = f.x.len();
        f.u = vec![0.0; n];
        f.v = vec![0.0; n];
        f.rho = vec![rho0; n];
        f.id = (0..n as u32).collect();
        Some(f)
    }

    /// The velocity of a wall particle that lies on (or beyond) the given sides: the side's
    /// own velocity if it is one side, at rest if it is a corner of two.
    fn velocity_of(&self, sides: &[Side]) -> [f64; 2] {
        match sides {
            [s] => self.walls[*s as usize].unwrap_or([0.0, 0.0]),
            _ => [0.0, 0.0],
        }
    }

    /// The paper's wall: one row of particles on each wall line at spacing `spacing`·Δx
    /// (Δx/2 in Liu & Liu 2003 `virt_part`; 1/spacing must be an integer), walked round the
    /// box side by side. A corner particle, on two wall lines, stays at rest; the others move
    /// with their side.
    pub fn wall_row(&self, spacing: f64) -> Vec<([f64; 2], [f64; 2])> {
        let per_dx = (1.0 / spacing).round() as usize;
        let s = self.dx / per_dx as f64;
        let [lx, ly] = self.hi();
        let per_side = per_dx * self.nx.max(self.ny);
        let mut out = Vec::new();
        for k in 0..per_side {
            let t = k as f64 * s;
            for (side, (x, y), len) in [
                (Side::Bottom, (t, 0.0), lx),
                (Side::Right, (lx, t), ly),
                (Side::Top, (lx - t, ly), lx),
                (Side::Left, (0.0, ly - t), ly),
            ] {
                if self.walls[side as usize].is_none() || t >= len {
                    continue;
                }
                let on: Vec<Side> = [
                    (Side::Bottom, y == 0.0),
                    (Side::Right, x == lx),
                    (Side::Top, y == ly),
                    (Side::Left, x == 0.0),
                ]
                .into_iter()
                .filter(|&(w, hit)| hit && self.walls[w as usize].is_some())
                .map(|(w, _)| w)
                .collect();
                out.push(([x, y], self.velocity_of(&on)));
            }
        }
        out
    }

    /// `layers` rows of lattice particles outside every wall, corners filled (Adami, Hu &
    /// Adams 2012; Morris, Fox & Zhu 1997), row by row. Along a periodic axis the rows span
    /// the period only; a particle beyond a side without a wall is left out.
    pub fn wall_lattice(&self, layers: usize) -> Vec<([f64; 2], [f64; 2])> {
        let nl = layers as i64;
        let (nx, ny) = (self.nx as i64, self.ny as i64);
        let [lx, ly] = self.hi();
        let span = |n: i64, periodic: bool| if periodic { 0..n } else { -nl..n + nl };
        let mut out = Vec::new();
        for j in span(ny, self.periodic[1]) {
            for i in span(nx, self.periodic[0]) {
                if (0..nx).contains(&i) && (0..ny).contains(&j) {
                    continue;
                }
                let (x, y) = ((i as f64 + 0.5) * self.dx, (j as f64 + 0.5) * self.dx);
                let beyond: Vec<Side> = [
                    (Side::Bottom, y < 0.0),
                    (Side::Right, x > lx),
                    (Side::Top, y > ly),
                    (Side::Left, x < 0.0),
                ]
                .into_iter()
                .filter(|&(_, hit)| hit)
                .map(|(w, _)| w)
                .collect();
                if beyond.iter().any(|&s| self.walls[s as usize].is_none()) {
                    continue;
                }
                out.push(([x, y], self.velocity_of(&beyond)));
            }
        }
        out
    }

    /// Wall particles at given positions with prescribed velocities, mass ρ₀Δx², density
    /// ρ₀ and pressure P(ρ₀); `continuity_prescribed` as in `Walls`.
    pub fn walls_from(
        &self,
        layout: Vec<([f64; 2], [f64; 2])>,
        rho0: f64,
        pressure_of_rho0: f64,
        continuity_prescribed: bool,
    ) -> Walls {
        self.walls_with_mass(layout, rho0, 1.0, pressure_of_rho0, continuity_prescribed)
    }

    /// The same with the particle mass `mass`·ρ₀Δx².
    pub fn walls_with_mass(
        &self,
        layout: Vec<([f64; 2], [f64; 2])>,
        rho0: f64,
        mass: f64,
        pressure_of_rho0: f64,
        continuity_prescribed: bool,
    ) -> Walls {
        let mut w = Walls {
            mass: mass * rho0 * self.dx * self.dx,
            ..Default::default()
        };
        for ([x, y], [u, v]) in layout {
            w.x.push(x);
            w.y.push(y);
            w.up.push(u);
            w.vp.push(v);
        }
        let n = w.x.len();
        w.continuity_prescribed = continuity_prescribed;
        w.in_continuity = true;
        (w.u, w.v, w.uc, w.vc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        w.set_factor(1.0);
        w.rho = vec![rho0; n];
        w.p = vec![pressure_of_rho0; n];
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cavity(nx: usize) -> BoxGeometry {
        BoxGeometry {
            nx,
            ny: nx,
            dx: 1.0 / nx as f64,
            walls: [
                Some([0.0, 0.0]),
                Some([0.0, 0.0]),
                Some([1.0, 0.0]),
                Some([0.0, 0.0]),
            ],
            periodic: [false, false],
        }
    }

    #[test]
    fn turned_lattice_has_the_spacing_and_count_of_the_aligned_one_off_the_axes() {
        let g = BoxGeometry {
            periodic: [true, true],
            walls: [None; 4],
            ..cavity(10)
        };
        assert!(BoxGeometry {
            nx: 12,
            ny: 12,
            ..g.clone()
        }
        .turned_fluid(1.0)
        .is_none());
        let f = g.turned_fluid(1.0).expect("5 divides 10");
        assert_eq!(f.len(), 100);
        let wrap = |d: f64| d - d.round();
        for a in 0..f.len() {
            assert!((0.0..1.0).contains(&f.x[a]) && (0.0..1.0).contains(&f.y[a]));
            let mut near = Vec::new();
            for b in (0..f.len()).filter(|&b| b != a) {
                let (rx, ry) = (wrap(f.x[b] - f.x[a]), wrap(f.y[b] - f.y[a]));
                let r = rx.hypot(ry) / g.dx;
                assert!(r > 1.0 - 1e-9, "pair at {r} dx");
                if r < 1.0 + 1e-9 {
                    near.push(ry.atan2(rx).to_degrees().rem_euclid(90.0));
                }
            }
            assert_eq!(near.len(), 4);
            assert!(near.iter().all(|d| (d - 36.87).abs() < 0.01), "{near:?}");
        }
    }

    #[test]
    fn paper_row_has_320_particles_and_a_lid_of_79() {
        let row = cavity(40).wall_row(0.5);
        assert_eq!(row.len(), 320);
        assert_eq!(row.iter().filter(|(_, v)| v[0] > 0.0).count(), 79);
    }

    #[test]
    fn lattice_moves_the_lid_strip_but_not_the_corner_blocks() {
        let g = cavity(10);
        let w = g.wall_lattice(3);
        assert_eq!(w.len(), 16 * 16 - 100);
        let moving: Vec<_> = w.iter().filter(|(_, v)| v[0] > 0.0).collect();
        assert_eq!(moving.len(), 30);
        assert!(moving
            .iter()
            .all(|(p, _)| p[1] > 1.0 && p[0] > 0.0 && p[0] < 1.0));
    }

    #[test]
    fn periodic_channel_has_walls_along_the_period_only() {
        let g = BoxGeometry {
            nx: 8,
            ny: 10,
            dx: 0.1,
            walls: [Some([0.0, 0.0]), None, Some([2.0, 0.0]), None],
            periodic: [true, false],
        };
        let w = g.wall_lattice(3);
        assert_eq!(w.len(), 2 * 3 * 8);
        assert_eq!(w.iter().filter(|(_, v)| v[0] == 2.0).count(), 24);
        assert!(w.iter().all(|(p, _)| (0.0..0.8).contains(&p[0])));
    }
}
