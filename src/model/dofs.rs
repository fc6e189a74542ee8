//! Degrees of freedom: their stable names (docs/model.md section 1), the paper's ordering of
//! the global vector, and the map from a named DOF to its index.

/// One of the four rope sections of the loop, in loop order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RopeSection {
    /// Hoist rope, sheave.car -> car.hitch.
    HoistCar,
    /// Compensation rope, car.frame -> tension.car.
    CompCar,
    /// Compensation rope, tension.cwt -> cwt.mass.
    CompCwt,
    /// Hoist rope, cwt.hitch -> sheave.cwt.
    HoistCwt,
}

impl RopeSection {
    pub const ALL: [RopeSection; 4] = [
        RopeSection::HoistCar,
        RopeSection::CompCar,
        RopeSection::CompCwt,
        RopeSection::HoistCwt,
    ];

    pub fn name(self) -> &'static str {
        match self {
            RopeSection::HoistCar => "hoist_car",
            RopeSection::CompCar => "comp_car",
            RopeSection::CompCwt => "comp_cwt",
            RopeSection::HoistCwt => "hoist_cwt",
        }
    }

    /// The section's end nodes (a, b) in loop order.
    pub fn ends(self) -> (Dof, Dof) {
        match self {
            RopeSection::HoistCar => (Dof::SheaveCar, Dof::CarHitch),
            RopeSection::CompCar => (Dof::CarFrame, Dof::TensionCar),
            RopeSection::CompCwt => (Dof::TensionCwt, Dof::CwtMass),
            RopeSection::HoistCwt => (Dof::CwtHitch, Dof::SheaveCwt),
        }
    }

    pub fn is_hoist(self) -> bool {
        matches!(self, RopeSection::HoistCar | RopeSection::HoistCwt)
    }
}

/// A named degree of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    Machine,
    SheaveCar,
    SheaveCwt,
    CarCabin,
    CarFrame,
    CarHitch,
    TensionCar,
    TensionCwt,
    CwtMass,
    CwtHitch,
    /// Interior node `k` (1..n-1) of a rope section, counted from its end `a`.
    Rope(RopeSection, u32),
}

impl Dof {
    pub fn name(self) -> String {
        match self {
            Dof::Machine => "machine".into(),
            Dof::SheaveCar => "sheave.car".into(),
            Dof::SheaveCwt => "sheave.cwt".into(),
            Dof::CarCabin => "car.cabin".into(),
            Dof::CarFrame => "car.frame".into(),
            Dof::CarHitch => "car.hitch".into(),
            Dof::TensionCar => "tension.car".into(),
            Dof::TensionCwt => "tension.cwt".into(),
            Dof::CwtMass => "cwt.mass".into(),
            Dof::CwtHitch => "cwt.hitch".into(),
            Dof::Rope(s, k) => format!("{}.{k}", s.name()),
        }
    }

    /// The group reported as "what moves most" in a mode table.
    pub fn group(self) -> &'static str {
        match self {
            Dof::Machine => "machine",
            Dof::SheaveCar | Dof::SheaveCwt => "traction sheave",
            Dof::CarCabin => "cabin",
            Dof::CarFrame | Dof::CarHitch => "car frame",
            Dof::TensionCar | Dof::TensionCwt => "tension sheave",
            Dof::CwtMass | Dof::CwtHitch => "counterweight",
            Dof::Rope(s, _) => match s {
                RopeSection::HoistCar => "hoist rope (car side)",
                RopeSection::CompCar => "comp rope (car side)",
                RopeSection::CompCwt => "comp rope (cwt side)",
                RopeSection::HoistCwt => "hoist rope (cwt side)",
            },
        }
    }

    /// Whether the DOF moves in the rigid loop mode (every loop node and the cabin).
    pub fn in_rigid_mode(self) -> bool {
        !matches!(self, Dof::Machine)
    }
}

/// The global DOF ordering for n segments per rope: the paper's
/// X = [x1, x2, x3, Xn1, x4, x5, x6, Xn3, x7, x8, Xn4, x9, x10, Xn2].
#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    segments: u32,
    dofs: Vec<Dof>,
}

impl DofMap {
    pub fn new(segments: u32) -> DofMap {
        let n = segments.max(1);
        let interior = |s: RopeSection| (1..n).map(move |k| Dof::Rope(s, k));
        let mut dofs = vec![Dof::Machine, Dof::SheaveCar, Dof::SheaveCwt];
        dofs.extend(interior(RopeSection::HoistCar));
        dofs.extend([Dof::CarCabin, Dof::CarFrame, Dof::CarHitch]);
        dofs.extend(interior(RopeSection::CompCar));
        dofs.extend([Dof::TensionCar, Dof::TensionCwt]);
        dofs.extend(interior(RopeSection::CompCwt));
        dofs.extend([Dof::CwtMass, Dof::CwtHitch]);
        dofs.extend(interior(RopeSection::HoistCwt));
        DofMap { segments: n, dofs }
    }

    pub fn len(&self) -> usize {
        self.dofs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.dofs.is_empty()
    }

    pub fn segments(&self) -> u32 {
        self.segments
    }

    pub fn dofs(&self) -> &[Dof] {
        &self.dofs
    }

    /// Index of a DOF. O(1): the layout is arithmetic in n.
    pub fn index(&self, dof: Dof) -> usize {
        let m = (self.segments - 1) as usize;
        match dof {
            Dof::Machine => 0,
            Dof::SheaveCar => 1,
            Dof::SheaveCwt => 2,
            Dof::Rope(RopeSection::HoistCar, k) => 2 + k as usize,
            Dof::CarCabin => 3 + m,
            Dof::CarFrame => 4 + m,
            Dof::CarHitch => 5 + m,
            Dof::Rope(RopeSection::CompCar, k) => 5 + m + k as usize,
            Dof::TensionCar => 6 + 2 * m,
            Dof::TensionCwt => 7 + 2 * m,
            Dof::Rope(RopeSection::CompCwt, k) => 7 + 2 * m + k as usize,
            Dof::CwtMass => 8 + 3 * m,
            Dof::CwtHitch => 9 + 3 * m,
            Dof::Rope(RopeSection::HoistCwt, k) => 9 + 3 * m + k as usize,
        }
    }

    /// The nodes of a rope section from end a to end b (n + 1 of them).
    pub fn rope_nodes(&self, section: RopeSection) -> Vec<usize> {
        let (a, b) = section.ends();
        let mut nodes = vec![self.index(a)];
        nodes.extend((1..self.segments).map(|k| self.index(Dof::Rope(section, k))));
        nodes.push(self.index(b));
        nodes
    }

    /// Index of a DOF by its public name (`car.cabin`, `hoist_car.3`).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name() == name)
    }

    pub fn names(&self) -> Vec<String> {
        self.dofs.iter().map(|d| d.name()).collect()
    }
}
