//! The substructures of docs/model.md section 2. Each one knows only its own DOFs and produces
//! local M, C, K blocks on them; [`super::assemble`] adds the blocks by the DOF map.

use nalgebra::DMatrix;

use super::dofs::{Dof, RopeSection};
use super::geometry::rope_length_at;
use crate::params::Params;

/// A substructure's matrices on its own DOFs (local numbering = order of `dofs`).
#[derive(Debug, Clone, PartialEq)]
pub struct Contribution {
    pub name: String,
    pub dofs: Vec<Dof>,
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
}

impl Contribution {
    fn zeros(name: impl Into<String>, dofs: Vec<Dof>) -> Contribution {
        let n = dofs.len();
        Contribution {
            name: name.into(),
            dofs,
            m: DMatrix::zeros(n, n),
            c: DMatrix::zeros(n, n),
            k: DMatrix::zeros(n, n),
        }
    }
}

/// Adds `coef * v v^T` to `a` (a spring or damper acting on the combination v . x).
fn add_outer(a: &mut DMatrix<f64>, v: &[f64], coef: f64) {
    for i in 0..v.len() {
        for j in 0..v.len() {
            a[(i, j)] += coef * v[i] * v[j];
        }
    }
}

/// Mass matrix of a sheave seen through its two rope contact points (x_a, x_b) with centre
/// y = (x_a - x_b)/2 and rim r theta = (x_a + x_b)/2: [[a, b], [b, a]].
fn sheave_mass(mass: f64, inertia: f64, radius: f64) -> (f64, f64) {
    let j = inertia / (radius * radius);
    ((mass + j) / 4.0, (j - mass) / 4.0)
}

/// Traction machine + sheave on (sheave.car, sheave.cwt, machine) (Lagrange, docs/model.md 2).
pub struct Traction {
    pub machine_mass: f64,
    pub k1: f64,
    pub c1: f64,
    pub k2: f64,
    pub c2: f64,
    pub sheave_mass: f64,
    pub inertia: f64,
    pub radius: f64,
}

impl Traction {
    /// g: the upper-rubber deflection y - x1 as a combination of (x2, x3, x1).
    pub const G: [f64; 3] = [0.5, -0.5, -1.0];

    pub fn contribution(&self) -> Contribution {
        let mut c = Contribution::zeros(
            "traction",
            vec![Dof::SheaveCar, Dof::SheaveCwt, Dof::Machine],
        );
        let (a, b) = sheave_mass(self.sheave_mass, self.inertia, self.radius);
        c.m[(0, 0)] = a;
        c.m[(1, 1)] = a;
        c.m[(0, 1)] = b;
        c.m[(1, 0)] = b;
        c.m[(2, 2)] = self.machine_mass;
        add_outer(&mut c.k, &Self::G, self.k2);
        add_outer(&mut c.k, &[0.0, 0.0, 1.0], self.k1);
        add_outer(&mut c.c, &Self::G, self.c2);
        add_outer(&mut c.c, &[0.0, 0.0, 1.0], self.c1);
        c
    }
}

/// Tension sheave on (tension.car, tension.cwt): no spring, a damper on its centre.
pub struct Tension {
    pub mass: f64,
    pub inertia: f64,
    pub radius: f64,
    pub damping: f64,
}

impl Tension {
    pub fn contribution(&self) -> Contribution {
        let mut c = Contribution::zeros("tension", vec![Dof::TensionCar, Dof::TensionCwt]);
        let (a, b) = sheave_mass(self.mass, self.inertia, self.radius);
        c.m[(0, 0)] = a;
        c.m[(1, 1)] = a;
        c.m[(0, 1)] = b;
        c.m[(1, 0)] = b;
        add_outer(&mut c.c, &[0.5, -0.5], self.damping);
        c
    }
}

/// Car hitch -- (k3, c3) -- frame -- (k4, c4) -- cabin (Newton).
pub struct CarFrame {
    pub frame_mass: f64,
    /// Cabin plus payload.
    pub cabin_mass: f64,
    pub k3: f64,
    pub c3: f64,
    pub k4: f64,
    pub c4: f64,
}

impl CarFrame {
    pub fn contribution(&self) -> Contribution {
        let mut c = Contribution::zeros("car", vec![Dof::CarHitch, Dof::CarFrame, Dof::CarCabin]);
        c.m[(1, 1)] = self.frame_mass;
        c.m[(2, 2)] = self.cabin_mass;
        add_outer(&mut c.k, &[1.0, -1.0, 0.0], self.k3);
        add_outer(&mut c.k, &[0.0, 1.0, -1.0], self.k4);
        add_outer(&mut c.c, &[1.0, -1.0, 0.0], self.c3);
        add_outer(&mut c.c, &[0.0, 1.0, -1.0], self.c4);
        c
    }
}

/// Counterweight hitch -- (k5, c5) -- counterweight.
pub struct Counterweight {
    pub mass: f64,
    pub k5: f64,
    pub c5: f64,
}

impl Counterweight {
    pub fn contribution(&self) -> Contribution {
        let mut c = Contribution::zeros("counterweight", vec![Dof::CwtHitch, Dof::CwtMass]);
        c.m[(1, 1)] = self.mass;
        add_outer(&mut c.k, &[1.0, -1.0], self.k5);
        add_outer(&mut c.c, &[1.0, -1.0], self.c5);
        c
    }
}

/// A lumped rope section: n springs n N E A / L, masses N rho L / n split to the ends.
#[derive(Debug, Clone, Copy)]
pub struct RopeSegments {
    pub section: RopeSection,
    pub length: f64,
    pub count: u32,
    pub density: f64,
    pub area: f64,
    pub modulus: f64,
    pub beta: f64,
    pub segments: u32,
}

impl RopeSegments {
    pub fn segment_stiffness(&self) -> f64 {
        self.segments as f64 * self.count as f64 * self.modulus * self.area / self.length
    }

    pub fn segment_mass(&self) -> f64 {
        self.count as f64 * self.density * self.length / self.segments as f64
    }

    pub fn segment_length(&self) -> f64 {
        self.length / self.segments as f64
    }

    pub fn total_mass(&self) -> f64 {
        self.count as f64 * self.density * self.length
    }

    /// The section's nodes from end a to end b.
    pub fn nodes(&self) -> Vec<Dof> {
        let (a, b) = self.section.ends();
        let mut d = vec![a];
        d.extend((1..self.segments).map(|k| Dof::Rope(self.section, k)));
        d.push(b);
        d
    }

    pub fn contribution(&self) -> Contribution {
        let mut c = Contribution::zeros(self.section.name(), self.nodes());
        let ks = self.segment_stiffness();
        let ms = self.segment_mass();
        for s in 0..self.segments as usize {
            let (i, j) = (s, s + 1);
            c.m[(i, i)] += ms / 2.0;
            c.m[(j, j)] += ms / 2.0;
            for (mat, coef) in [(&mut c.k, ks), (&mut c.c, self.beta * ks)] {
                mat[(i, i)] += coef;
                mat[(j, j)] += coef;
                mat[(i, j)] -= coef;
                mat[(j, i)] -= coef;
            }
        }
        c
    }
}

/// The rope section of `p` at car position `z`.
pub fn rope_section(p: &Params, section: RopeSection, z: f64) -> RopeSegments {
    let rope = if section.is_hoist() {
        &p.hoist_rope
    } else {
        &p.comp_rope
    };
    RopeSegments {
        section,
        length: rope_length_at(p, section, z),
        count: rope.count,
        density: rope.density,
        area: rope.area,
        modulus: rope.modulus,
        beta: rope.damping_beta,
        segments: p.hoistway.segments,
    }
}

/// Every substructure of the elevator at car position `z`.
pub fn all(p: &Params, z: f64) -> Vec<Contribution> {
    let mut out = vec![
        Traction {
            machine_mass: p.machine.mass,
            k1: p.machine.rubber_lower_k,
            c1: p.machine.rubber_lower_c,
            k2: p.machine.rubber_upper_k,
            c2: p.machine.rubber_upper_c,
            sheave_mass: p.sheave.mass,
            inertia: p.sheave.inertia,
            radius: p.sheave.radius,
        }
        .contribution(),
        Tension {
            mass: p.tension_sheave.mass,
            inertia: p.tension_sheave.inertia,
            radius: p.tension_sheave.radius,
            damping: p.tension_sheave.damping,
        }
        .contribution(),
        CarFrame {
            frame_mass: p.car.frame_mass,
            cabin_mass: p.cabin_total_mass(),
            k3: p.car.hitch_k,
            c3: p.car.hitch_c,
            k4: p.car.floor_k,
            c4: p.car.floor_c,
        }
        .contribution(),
        Counterweight {
            mass: p.counterweight.mass,
            k5: p.counterweight.hitch_k,
            c5: p.counterweight.hitch_c,
        }
        .contribution(),
    ];
    out.extend(RopeSection::ALL.map(|s| rope_section(p, s, z).contribution()));
    out
}
