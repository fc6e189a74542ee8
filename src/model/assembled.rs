//! The `Model` value: the substructures' blocks added into global M, C, K by the DOF
//! map, and the static rope stresses along each section.

use nalgebra::{DMatrix, DVector};

use super::dofs::{Dof, DofMap, RopeSection};
use super::geometry;
use super::substructures::{self, Contribution, RopeSegments};
use crate::error::Error;
use crate::params::{Params, GRAVITY};

/// Adds each contribution's local blocks into global matrices by the DOF map.
pub fn assemble(map: &DofMap, parts: &[Contribution]) -> [DMatrix<f64>; 3] {
    let n = map.len();
    let mut out = [
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
    ];
    for part in parts {
        let idx: Vec<usize> = part.dofs.iter().map(|&d| map.index(d)).collect();
        for (global, local) in out.iter_mut().zip([&part.m, &part.c, &part.k]) {
            for (li, &gi) in idx.iter().enumerate() {
                for (lj, &gj) in idx.iter().enumerate() {
                    global[(gi, gj)] += local[(li, lj)];
                }
            }
        }
    }
    out
}

/// Static stress at the upper and lower end of every segment of a section, Pa.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticStress {
    /// Per segment (in loop order from end a): (upper end, lower end).
    pub segments: Vec<(f64, f64)>,
}

/// The linearised elevator at one car position.
#[derive(Debug, Clone)]
pub struct Model {
    pub params: Params,
    /// Car position z the rope lengths were taken at, m.
    pub position: f64,
    pub dofs: DofMap,
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
    /// The four rope sections in loop order.
    pub ropes: [RopeSegments; 4],
}

impl Model {
    /// Validates `p` and assembles the model at `p.hoistway.position`.
    pub fn new(p: &Params) -> Result<Model, Error> {
        p.validate()?;
        geometry::validate(p)?;
        Ok(Model::at_position(p, p.hoistway.position))
    }

    /// Assembles at car position `z` without re-validating (the travel scenario moves z;
    /// the caller keeps z inside the hoistway).
    pub fn at_position(p: &Params, z: f64) -> Model {
        let dofs = DofMap::new(p.hoistway.segments);
        let parts = substructures::all(p, z);
        let [m, c, k] = assemble(&dofs, &parts);
        Model {
            params: *p,
            position: z,
            dofs,
            m,
            c,
            k,
            ropes: RopeSection::ALL.map(|s| substructures::rope_section(p, s, z)),
        }
    }

    pub fn n(&self) -> usize {
        self.dofs.len()
    }

    pub fn index(&self, dof: Dof) -> usize {
        self.dofs.index(dof)
    }

    pub fn rope(&self, section: RopeSection) -> &RopeSegments {
        &self.ropes[section as usize]
    }

    /// The rigid loop mode's shape (not normalised): 1 on every loop node and the cabin,
    /// 0 on the machine. K r = 0 exactly.
    pub fn rigid_shape(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.n(),
            self.dofs
                .dofs()
                .iter()
                .map(|d| if d.in_rigid_mode() { 1.0 } else { 0.0 }),
        )
    }

    /// Modal mass of the rigid loop mode, r^T M r, kg.
    pub fn rigid_modal_mass(&self) -> f64 {
        let r = self.rigid_shape();
        (r.transpose() * &self.m * &r)[(0, 0)]
    }

    /// Static stress along each section (docs/model.md section 5): weight hanging below a
    /// point divided by the section's metallic area N A.
    pub fn static_stress(&self, section: RopeSection) -> StaticStress {
        let p = &self.params;
        let g = GRAVITY;
        let rope = self.rope(section);
        let n = rope.segments as usize;
        let seg = rope.segment_length();
        let line = rope.count as f64 * rope.density; // kg per metre of the section
        let area = rope.count as f64 * rope.area;
        let half_tension = p.tension_sheave.mass / 2.0;
        // Weight at the lower end of the section, and whether end a is the upper end.
        let (hanging, a_is_top) = match section {
            RopeSection::HoistCar => (
                p.car.frame_mass
                    + p.cabin_total_mass()
                    + self.rope(RopeSection::CompCar).total_mass()
                    + half_tension,
                true,
            ),
            RopeSection::HoistCwt => (
                p.counterweight.mass + self.rope(RopeSection::CompCwt).total_mass() + half_tension,
                false,
            ),
            RopeSection::CompCar => (half_tension, true),
            RopeSection::CompCwt => (half_tension, false),
        };
        // Stress at a point with `below` metres of this rope under it.
        let at = |below: f64| g * (hanging + line * below) / area;
        let len = rope.length;
        let segments = (0..n)
            .map(|i| {
                let (d0, d1) = (i as f64 * seg, (i + 1) as f64 * seg);
                if a_is_top {
                    // Distance from end a is depth below the top.
                    (at(len - d0), at(len - d1))
                } else {
                    // Distance from end a (bottom) is the rope below the point.
                    (at(d1), at(d0))
                }
            })
            .collect();
        StaticStress { segments }
    }
}
