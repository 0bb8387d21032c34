//! Vehicle parameters: the one table (name, unit, section, range, provenance, paper value)
//! from which the struct, the preset, validation and the catalogue the binding exports all come.

use crate::error::{KdsError, Result};

/// Which vehicle a model describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suspension {
    /// VCS: springs, dampers, tyres and two solid anti-roll bars (14 states).
    Conventional,
    /// VKDS: split bars joined by cylinders and two fluid circuits (32 states).
    Kds,
}

impl Suspension {
    /// Every suspension's name, the VKDS first.
    pub const NAMES: [&'static str; 2] = ["kds", "conventional"];

    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "conventional" | "vcs" => Ok(Suspension::Conventional),
            "kds" | "vkds" => Ok(Suspension::Kds),
            other => Err(KdsError::invalid_input(
                "suspension",
                format!("must be one of {:?}, got '{other}'", Suspension::NAMES),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Suspension::Conventional => "conventional",
            Suspension::Kds => "kds",
        }
    }
}

/// Which vehicles read a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UsedBy {
    Both,
    Conventional,
    Kds,
}

impl UsedBy {
    pub fn includes(self, suspension: Suspension) -> bool {
        match self {
            UsedBy::Both => true,
            UsedBy::Conventional => suspension == Suspension::Conventional,
            UsedBy::Kds => suspension == Suspension::Kds,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            UsedBy::Both => "both",
            UsedBy::Conventional => "conventional",
            UsedBy::Kds => "kds",
        }
    }
}

/// The admissible range of a parameter (always finite as well).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    Positive,
    NonNegative,
    Finite,
    Closed(f64, f64),
}

impl Bound {
    fn check(self, name: &str, value: f64) -> Result<()> {
        let fail = |reason: String| Err(invalid_parameter(name, value, reason));
        if !value.is_finite() {
            return fail("must be finite".into());
        }
        match self {
            Bound::Positive if value <= 0.0 => fail("must be > 0".into()),
            Bound::NonNegative if value < 0.0 => fail("must be >= 0".into()),
            Bound::Closed(lo, hi) if !(lo..=hi).contains(&value) => {
                fail(format!("must lie in [{lo}, {hi}]"))
            }
            _ => Ok(()),
        }
    }
    pub fn describe(self) -> String {
        match self {
            Bound::Positive => "> 0".into(),
            Bound::NonNegative => ">= 0".into(),
            Bound::Finite => "finite".into(),
            Bound::Closed(lo, hi) => format!("in [{lo}, {hi}]"),
        }
    }
}

/// Where the preset's value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Provenance {
    /// Given in the paper's parameter list.
    Paper,
    /// Not given by the paper; identified so that the model reproduces its published modes.
    Identified,
}

impl Provenance {
    pub fn name(self) -> &'static str {
        match self {
            Provenance::Paper => "paper",
            Provenance::Identified => "identified",
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct ParamSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub section: &'static str,
    pub used_by: UsedBy,
    pub bound: Bound,
    /// The physically plausible range (lo, hi), SI, both ends included: far beyond any road
    /// vehicle, but it refuses absurd magnitudes (1e-300 kg, 1e300 N/m) that would make the
    /// derived matrices overflow or the integrators crawl. The preset lies inside.
    pub plausible: (f64, f64),
    pub provenance: Provenance,
    pub paper_value: f64,
    pub description: &'static str,
}

// Each row: name [unit, TOML section, used by, sign rule, plausible range, provenance] =
// preset value, description.
macro_rules! parameters {
    ($( $field:ident [$unit:literal, $section:literal, $used:ident, $bound:expr, $plausible:expr, $prov:ident] = $value:expr, $desc:literal; )*) => {
        /// All parameters of either vehicle, SI units. Parameters a suspension does not read
        /// may hold NaN (unset).
        #[expect(non_snake_case, reason = "MODEL.md's symbols: D and d, P_0 and P_p differ in case")]
        #[derive(Clone, Debug, PartialEq)]
        pub struct Params { $( pub $field: f64, )* }

        pub const PARAMETERS: &[ParamSpec] = &[ $( ParamSpec {
            name: stringify!($field), unit: $unit, section: $section, used_by: UsedBy::$used,
            bound: $bound, plausible: $plausible, provenance: Provenance::$prov,
            paper_value: $value, description: $desc,
        }, )* ];

        impl Params {
            /// The "paper" preset of MODEL.md section 5.
            pub fn paper() -> Self { Params { $( $field: $value, )* } }

            /// Every parameter NaN: the start of a set filled by name.
            pub fn unset() -> Self { Params { $( $field: f64::NAN, )* } }

            pub fn get(&self, name: &str) -> Option<f64> {
                match name { $( stringify!($field) => Some(self.$field), )* _ => None }
            }

            pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
                match name {
                    $( stringify!($field) => { self.$field = value; Ok(()) } )*
                    other => Err(invalid_parameter(
                        other, value, "is not a parameter of the catalogue",
                    )),
                }
            }
        }
    };
}

parameters! {
    m_s     ["kg", "body", Both, Bound::Positive, (10.0, 1e5), Paper] = 1558.0, "sprung mass";
    I_theta ["kg m^2", "body", Both, Bound::Positive, (0.1, 1e6), Paper] = 2381.0, "pitch moment of inertia of the sprung mass (the paper's list labels it I_xx; swapped)";
    I_phi   ["kg m^2", "body", Both, Bound::Positive, (0.1, 1e6), Paper] = 600.0, "roll moment of inertia of the sprung mass (the paper's list labels it I_yy; swapped)";
    a       ["m", "body", Both, Bound::Positive, (0.05, 20.0), Paper] = 1.25, "distance from the sprung-mass CG to the front axle";
    b       ["m", "body", Both, Bound::Positive, (0.05, 20.0), Paper] = 1.53, "distance from the sprung-mass CG to the rear axle";
    t_f     ["m", "body", Both, Bound::Positive, (0.05, 5.0), Paper] = 0.6, "front half track";
    t_r     ["m", "body", Both, Bound::Positive, (0.05, 5.0), Paper] = 0.5, "rear half track";
    h       ["m", "body", Both, Bound::Finite, (-5.0, 5.0), Identified] = 0.5, "CG height above the roll axis; roll moment M_x = m_s h a_y";
    m_uf    ["kg", "suspension", Both, Bound::Positive, (0.1, 1e4), Paper] = 96.4, "unsprung mass of each front wheel";
    m_ur    ["kg", "suspension", Both, Bound::Positive, (0.1, 1e4), Paper] = 105.6, "unsprung mass of each rear wheel";
    k_sf    ["N/m", "suspension", Both, Bound::NonNegative, (0.0, 1e8), Paper] = 36.6e3, "front suspension spring rate (at the wheel)";
    k_sr    ["N/m", "suspension", Both, Bound::NonNegative, (0.0, 1e8), Paper] = 42.7e3, "rear suspension spring rate (at the wheel)";
    c_sf    ["N s/m", "suspension", Both, Bound::NonNegative, (0.0, 1e7), Paper] = 3000.0, "front damper coefficient (at the wheel)";
    c_sr    ["N s/m", "suspension", Both, Bound::NonNegative, (0.0, 1e7), Paper] = 2700.0, "rear damper coefficient (at the wheel)";
    k_t     ["N/m", "suspension", Both, Bound::Positive, (1e3, 1e9), Paper] = 381.0e3, "tyre vertical stiffness (all four wheels)";
    k_arb_f ["N/m", "anti_roll_bars", Conventional, Bound::NonNegative, (0.0, 1e8), Paper] = 45.0e3, "front anti-roll bar stiffness";
    k_arb_r ["N/m", "anti_roll_bars", Conventional, Bound::NonNegative, (0.0, 1e8), Paper] = 8.0e3, "rear anti-roll bar stiffness";
    eta_f   ["1", "anti_roll_bars", Conventional, Bound::NonNegative, (0.0, 10.0), Identified] = 0.396, "front bar motion ratio; wheel rate k_af = eta_f^2 k_arb_f (7.06 N/mm)";
    eta_r   ["1", "anti_roll_bars", Conventional, Bound::NonNegative, (0.0, 10.0), Identified] = 0.592, "rear bar motion ratio; wheel rate k_ar = eta_r^2 k_arb_r (2.80 N/mm)";
    l_1     ["m", "kds_bars", Kds, Bound::Positive, (1e-3, 5.0), Identified] = 0.25, "outer (wheel) arm length of each KDS half-bar";
    l_2     ["m", "kds_bars", Kds, Bound::Positive, (1e-3, 5.0), Identified] = 0.06, "inner (cylinder) arm length of each KDS half-bar";
    K_h_f   ["N m/rad", "kds_bars", Kds, Bound::Positive, (1.0, 1e8), Identified] = 17.6e3, "torsional stiffness of each front KDS half-bar";
    K_h_r   ["N m/rad", "kds_bars", Kds, Bound::Positive, (1.0, 1e8), Identified] = 7.0e3, "torsional stiffness of each rear KDS half-bar";
    I_bar   ["kg m^2", "kds_bars", Kds, Bound::Positive, (1e-6, 100.0), Identified] = 0.005, "rotary inertia of each half-bar";
    D       ["m", "cylinders", Kds, Bound::Positive, (1e-3, 1.0), Paper] = 0.05, "cylinder bore";
    d       ["m", "cylinders", Kds, Bound::Positive, (1e-4, 1.0), Paper] = 0.03, "piston-rod diameter (d < D)";
    V_c0    ["m^3", "cylinders", Kds, Bound::Positive, (1e-7, 1.0), Identified] = 0.1e-3, "volume of each chamber (with its fittings) at mid stroke";
    H       ["Pa s/m^3", "cylinders", Kds, Bound::Positive, (1e6, 1e30), Identified] = 1.0e13, "cross-piston leakage resistance";
    rho     ["kg/m^3", "fluid", Kds, Bound::Positive, (100.0, 2e4), Paper] = 870.0, "fluid density";
    E       ["Pa", "fluid", Kds, Bound::Positive, (1e6, 1e11), Paper] = 1400.0e6, "fluid bulk modulus";
    mu      ["Pa s", "fluid", Kds, Bound::NonNegative, (0.0, 10.0), Identified] = 0.040, "fluid dynamic viscosity (46 cSt)";
    l_p     ["m", "lines", Kds, Bound::Positive, (1e-3, 100.0), Identified] = 3.0, "length of each line from a chamber to its accumulator";
    d_p     ["m", "lines", Kds, Bound::Positive, (1e-4, 0.5), Identified] = 0.010, "inner diameter of each line";
    R_v     ["Pa s/m^3", "lines", Kds, Bound::NonNegative, (0.0, 1e14), Identified] = 1.71e9, "damper-valve linear loss of each line";
    K_v     ["Pa s^2/m^6", "lines", Kds, Bound::NonNegative, (0.0, 1e20), Identified] = 0.0, "quadratic (orifice) valve loss of each line; off in the preset";
    V_p     ["m^3", "accumulators", Kds, Bound::Positive, (1e-7, 1.0), Paper] = 0.65e-3, "accumulator gas volume at precharge";
    P_p     ["Pa", "accumulators", Kds, Bound::Positive, (1e4, 1e9), Paper] = 20.0e5, "accumulator precharge pressure";
    P_0     ["Pa", "accumulators", Kds, Bound::Positive, (1e4, 1e9), Paper] = 40.0e5, "mean (static) system pressure, P_0 >= P_p";
    n       ["1", "accumulators", Kds, Bound::Closed(1.0, 5.0 / 3.0), (1.0, 5.0 / 3.0), Identified] = 1.4, "polytropic index of the accumulator gas (1 isothermal .. 5/3)";
}

impl Params {
    /// Check every parameter `suspension` reads, and the relations between them.
    pub fn validate(&self, suspension: Suspension) -> Result<()> {
        // Unused parameters may be unset (NaN); any value that is given must still be sound.
        for spec in PARAMETERS {
            let value = self.get(spec.name).unwrap_or(f64::NAN);
            if value.is_nan() && !spec.used_by.includes(suspension) {
                continue;
            }
            if value.is_nan() {
                return Err(invalid_parameter(
                    spec.name,
                    value,
                    format!(
                        "is required by the {} vehicle (missing or NaN)",
                        suspension.name()
                    ),
                ));
            }
            spec.bound.check(spec.name, value)?;
            let (lo, hi) = spec.plausible;
            if !(lo..=hi).contains(&value) {
                return Err(invalid_parameter(
                    spec.name,
                    value,
                    format!(
                        "is outside its plausible range [{lo:e}, {hi:e}] {} ({})",
                        spec.unit, spec.description
                    ),
                ));
            }
        }
        if suspension == Suspension::Kds {
            if self.d >= self.D {
                return Err(invalid_parameter(
                    "d",
                    self.d,
                    format!("(rod diameter) must be < D = {:e} m", self.D),
                ));
            }
            if self.P_0 < self.P_p {
                return Err(invalid_parameter(
                    "P_0",
                    self.P_0,
                    format!(
                        "must be >= the precharge P_p = {:e} Pa (below it an accumulator holds no fluid)",
                        self.P_p
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The error for parameter `name` (value `value`), its unit looked up in the catalogue ("" for
/// a name that is not a parameter).
pub fn invalid_parameter(name: &str, value: f64, reason: impl Into<String>) -> KdsError {
    KdsError::InvalidParameter {
        name: name.to_string(),
        value,
        unit: spec(name).map_or("", |s| s.unit).to_string(),
        reason: reason.into(),
    }
}

/// Look up a parameter's specification by name.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    PARAMETERS.iter().find(|s| s.name == name)
}
