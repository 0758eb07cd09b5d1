//! Platform parameters: geometry, bodies, legs and actuators, with the parameter file of
//! `docs/parameters.md` (TOML, or the same keys as JSON / a Python dict).
//!
//! # The default platform
//! A symmetric 6-6 platform (docs/parameters.md §2): base radius 0.10 m, platform radius 0.08 m,
//! base joints at `120°k ± 10°`, platform joints at `120°k + 60° ± a_p` with
//! `a_p ≈ 9.1347°` so that every leg is 0.22 m long at the home pose `z = 0.21 m`.
//! Platform: 1.5 kg thin disc of radius 0.08 m (`I = diag(m r²/4, m r²/4, m r²/2)`), centre of
//! mass at T's origin. Legs: lower body 0.3 kg at 0.05 m from the base joint,
//! `I1 = 1e-4 kg·m²`; upper body 0.15 kg at 0.05 m from the platform joint, `I2 = 4e-5 kg·m²`;
//! no viscous friction; stroke [0.18, 0.32] m (Case 1 of the paper needs 0.3025 m).
//! Actuators: a DC motor and ball screw per leg with `R_a` = 1 Ω, `L_a` = 1 mH,
//! `k_T = k_b` = 0.05 (SI), `J_m` = 1e-6 kg·m², `b_m` = 1e-6 N·m·s/rad, lead 4 mm,
//! `V_max` = 24 V. docs/parameters.md documents every key and default, and
//! docs/equations.md quotes reference values for this platform (gravity hold 4.142 N per leg,
//! `M_q` diagonal 3.330 kg, ...).

use nalgebra::{Matrix3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Mass properties of each leg's two bodies and the prismatic joint (identical for all legs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegParams {
    /// Lower body (cylinder and motor) mass `m1`, kg.
    pub lower_mass: f64,
    /// Distance `e1` of the lower body's centre of mass from the base joint, m.
    pub lower_com: f64,
    /// Transverse inertia `I1` of the lower body about its centre of mass, kg·m².
    pub lower_inertia: f64,
    /// Upper body (piston rod) mass `m2`, kg.
    pub upper_mass: f64,
    /// Distance `e2` of the upper body's centre of mass from the platform joint, m.
    pub upper_com: f64,
    /// Transverse inertia `I2` of the upper body about its centre of mass, kg·m².
    pub upper_inertia: f64,
    /// Viscous friction `c_v` of the prismatic joint, N·s/m.
    pub viscous_friction: f64,
    /// Shortest leg length `L_min`, m.
    pub stroke_min: f64,
    /// Longest leg length `L_max`, m.
    pub stroke_max: f64,
}

/// A DC motor driving a ball screw (seed eq. 9–10, docs/parameters.md §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DcMotorParams {
    /// Armature resistance `R_a`, Ω.
    pub armature_resistance: f64,
    /// Armature inductance `L_a`, H.
    pub armature_inductance: f64,
    /// Torque constant `k_T`, N·m/A.
    pub torque_constant: f64,
    /// Back-EMF constant `k_b`, V·s/rad.
    pub back_emf_constant: f64,
    /// Rotor inertia `J_m`, kg·m².
    pub rotor_inertia: f64,
    /// Rotor viscous damping `b_m`, N·m·s/rad.
    pub rotor_damping: f64,
    /// Screw lead `p_s`, m per revolution.
    pub screw_lead: f64,
    /// Supply voltage bound `V_max`, V.
    pub max_voltage: f64,
}

impl DcMotorParams {
    /// Screw ratio `N = 2π/p_s`, rad of motor per metre of leg.
    pub fn ratio(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.screw_lead
    }
    /// Rotor inertia reflected to the leg, `J_r = J_m N²`, kg.
    pub fn reflected_inertia(&self) -> f64 {
        self.rotor_inertia * self.ratio().powi(2)
    }
    /// Rotor damping reflected to the leg, `b_r = b_m N²`, N·s/m.
    pub fn reflected_damping(&self) -> f64 {
        self.rotor_damping * self.ratio().powi(2)
    }
    /// Force per ampere, `N k_T`, N/A.
    pub fn force_constant(&self) -> f64 {
        self.ratio() * self.torque_constant
    }
}

/// What drives the legs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Actuator {
    /// The commanded axial force is applied directly.
    Ideal,
    /// A DC motor and ball screw per leg, with the armature current as state.
    DcMotor(DcMotorParams),
}

/// A complete Stewart platform: geometry, bodies, legs, actuators and gravity.
///
/// Built by [`Platform::default`], [`Platform::from_toml_str`] or [`Platform::from_json_str`];
/// fields are public for reading, and [`Platform::validate`] checks a hand-modified value.
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// Gravity in B, m/s².
    pub gravity: Vector3<f64>,
    /// Base joint centres `b_i` in B, m.
    pub base_joints: [Vector3<f64>; 6],
    /// Platform joint centres `p_i` in T, m.
    pub platform_joints: [Vector3<f64>; 6],
    /// Home pose `[px, py, pz, roll, pitch, yaw]`, m and rad.
    pub home_pose: Vector6<f64>,
    /// Platform mass `m_p`, kg.
    pub mass: f64,
    /// Platform centre of mass `c_p` in T, m.
    pub com: Vector3<f64>,
    /// Platform inertia `I_p` about its centre of mass, in T, kg·m².
    pub inertia: Matrix3<f64>,
    /// Leg bodies, friction and stroke.
    pub legs: LegParams,
    /// Actuators.
    pub actuator: Actuator,
}

/// Angle `a_p` (rad) of the default geometry that makes every leg `leg` long at height `z`.
fn default_platform_angle(rb: f64, rp: f64, z: f64, leg: f64) -> f64 {
    let d2 = leg * leg - z * z;
    let cos_delta = (rb * rb + rp * rp - d2) / (2.0 * rb * rp);
    50f64.to_radians() - cos_delta.acos()
}

impl Default for Platform {
    fn default() -> Self {
        let (rb, rp, z_home, l_home) = (0.10, 0.08, 0.21, 0.22);
        let ap = default_platform_angle(rb, rp, z_home, l_home);
        let d = f64::to_radians;
        let base_angles = [d(-10.0), d(10.0), d(110.0), d(130.0), d(230.0), d(250.0)];
        let plat_angles = [
            d(300.0) + ap,
            d(60.0) - ap,
            d(60.0) + ap,
            d(180.0) - ap,
            d(180.0) + ap,
            d(300.0) - ap,
        ];
        let on_circle = |r: f64, a: f64| Vector3::new(r * a.cos(), r * a.sin(), 0.0);
        let mass = 1.5;
        let disc = mass * rp * rp / 4.0;
        Platform {
            gravity: Vector3::new(0.0, 0.0, -9.81),
            base_joints: base_angles.map(|a| on_circle(rb, a)),
            platform_joints: plat_angles.map(|a| on_circle(rp, a)),
            home_pose: Vector6::new(0.0, 0.0, z_home, 0.0, 0.0, 0.0),
            mass,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(disc, disc, 2.0 * disc)),
            legs: LegParams {
                lower_mass: 0.3,
                lower_com: 0.05,
                lower_inertia: 1.0e-4,
                upper_mass: 0.15,
                upper_com: 0.05,
                upper_inertia: 4.0e-5,
                viscous_friction: 0.0,
                stroke_min: 0.18,
                stroke_max: 0.32,
            },
            actuator: Actuator::DcMotor(DcMotorParams {
                armature_resistance: 1.0,
                armature_inductance: 1.0e-3,
                torque_constant: 0.05,
                back_emf_constant: 0.05,
                rotor_inertia: 1.0e-6,
                rotor_damping: 1.0e-6,
                screw_lead: 0.004,
                max_voltage: 24.0,
            }),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The parameter file. Every key is optional (a missing key takes the default); unknown keys are
// refused by serde and reported with their path.

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRoot {
    #[serde(skip_serializing_if = "Option::is_none")]
    gravity: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    geometry: Option<FileGeometry>,
    #[serde(skip_serializing_if = "Option::is_none")]
    platform: Option<FileBody>,
    #[serde(skip_serializing_if = "Option::is_none")]
    legs: Option<FileLegs>,
    #[serde(skip_serializing_if = "Option::is_none")]
    actuator: Option<FileActuator>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileGeometry {
    base_joints: Option<Vec<Vec<f64>>>,
    platform_joints: Option<Vec<Vec<f64>>>,
    home_pose: Option<Vec<f64>>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileBody {
    mass: Option<f64>,
    com: Option<Vec<f64>>,
    inertia: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLegs {
    lower_mass: Option<f64>,
    lower_com: Option<f64>,
    lower_inertia: Option<f64>,
    upper_mass: Option<f64>,
    upper_com: Option<f64>,
    upper_inertia: Option<f64>,
    viscous_friction: Option<f64>,
    stroke: Option<Vec<f64>>,
}

#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileActuator {
    kind: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    armature_resistance: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    armature_inductance: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    torque_constant: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    back_emf_constant: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotor_inertia: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rotor_damping: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    screw_lead: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_voltage: Option<f64>,
}

/// The actuator kind's name in the parameter file.
pub const DC_MOTOR_KIND: &str = "dc_motor_ball_screw";
/// The explicit name of ideal force actuators (equivalent to no `[actuator]` table).
pub const IDEAL_KIND: &str = "ideal";

fn vec3(key: &str, v: &[f64]) -> Result<Vector3<f64>> {
    if v.len() != 3 {
        return Err(Error::parameter(
            key,
            format!("expected 3 numbers, got {}", v.len()),
        ));
    }
    finite(key, v)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn finite(key: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(Error::parameter(
            format!("{key}[{i}]"),
            format!("{} is not finite", v[i]),
        )),
        None => Ok(()),
    }
}

fn rows6(key: &str, rows: &[Vec<f64>]) -> Result<[Vector3<f64>; 6]> {
    if rows.len() != 6 {
        return Err(Error::parameter(
            key,
            format!("expected 6 rows of [x, y, z], got {} rows", rows.len()),
        ));
    }
    let mut out = [Vector3::zeros(); 6];
    for (i, row) in rows.iter().enumerate() {
        out[i] = vec3(&format!("{key}[{i}]"), row)?;
    }
    Ok(out)
}

fn matrix3(key: &str, rows: &[Vec<f64>]) -> Result<Matrix3<f64>> {
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return Err(Error::parameter(key, "expected a 3×3 array of numbers"));
    }
    let mut m = Matrix3::zeros();
    for (i, row) in rows.iter().enumerate() {
        finite(&format!("{key}[{i}]"), row)?;
        for j in 0..3 {
            m[(i, j)] = row[j];
        }
    }
    Ok(m)
}

fn scalar(key: &str, v: f64, min: f64, strict: bool) -> Result<f64> {
    let ok = v.is_finite() && if strict { v > min } else { v >= min };
    if ok {
        Ok(v)
    } else {
        let rel = if strict { ">" } else { ">=" };
        Err(Error::parameter(
            key,
            format!("{v} must be finite and {rel} {min}"),
        ))
    }
}

fn to_rows(v: &[Vector3<f64>; 6]) -> Vec<Vec<f64>> {
    v.iter().map(|p| vec![p[0], p[1], p[2]]).collect()
}

fn parse_error(e: impl std::fmt::Display, path: String) -> Error {
    let key = if path.is_empty() || path == "." {
        "(root)".to_string()
    } else {
        path
    };
    Error::parameter(key, e.to_string())
}

impl Platform {
    /// Parses a parameter file in TOML (docs/parameters.md) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let de = toml::Deserializer::parse(text)
            .map_err(|e| Error::parameter("(file)", format!("not valid TOML: {}", e.message())))?;
        let root: FileRoot = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            parse_error(e.inner().message(), path)
        })?;
        Self::from_file(root)
    }

    /// Parses the parameter file's keys given as JSON (the form of a Python dict) and validates.
    pub fn from_json_str(text: &str) -> Result<Self> {
        let mut de = serde_json::Deserializer::from_str(text);
        let root: FileRoot = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            parse_error(e.inner(), path)
        })?;
        Self::from_file(root)
    }

    /// The parameter file of this platform as TOML; every key is written.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.to_file()).expect("the parameter file always serialises")
    }

    /// The parameter file of this platform as JSON; every key is written.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string(&self.to_file()).expect("the parameter file always serialises")
    }

    fn to_file(&self) -> FileRoot {
        let l = &self.legs;
        FileRoot {
            gravity: Some(self.gravity.iter().copied().collect()),
            geometry: Some(FileGeometry {
                base_joints: Some(to_rows(&self.base_joints)),
                platform_joints: Some(to_rows(&self.platform_joints)),
                home_pose: Some(self.home_pose.iter().copied().collect()),
            }),
            platform: Some(FileBody {
                mass: Some(self.mass),
                com: Some(self.com.iter().copied().collect()),
                inertia: Some(
                    (0..3)
                        .map(|i| (0..3).map(|j| self.inertia[(i, j)]).collect())
                        .collect(),
                ),
            }),
            legs: Some(FileLegs {
                lower_mass: Some(l.lower_mass),
                lower_com: Some(l.lower_com),
                lower_inertia: Some(l.lower_inertia),
                upper_mass: Some(l.upper_mass),
                upper_com: Some(l.upper_com),
                upper_inertia: Some(l.upper_inertia),
                viscous_friction: Some(l.viscous_friction),
                stroke: Some(vec![l.stroke_min, l.stroke_max]),
            }),
            actuator: match &self.actuator {
                Actuator::Ideal => None,
                Actuator::DcMotor(m) => Some(FileActuator {
                    kind: Some(DC_MOTOR_KIND.to_string()),
                    armature_resistance: Some(m.armature_resistance),
                    armature_inductance: Some(m.armature_inductance),
                    torque_constant: Some(m.torque_constant),
                    back_emf_constant: Some(m.back_emf_constant),
                    rotor_inertia: Some(m.rotor_inertia),
                    rotor_damping: Some(m.rotor_damping),
                    screw_lead: Some(m.screw_lead),
                    max_voltage: Some(m.max_voltage),
                }),
            },
        }
    }

    fn from_file(f: FileRoot) -> Result<Self> {
        let d = Platform::default();
        let mut p = d.clone();
        if let Some(g) = &f.gravity {
            p.gravity = vec3("gravity", g)?;
        }
        if let Some(g) = &f.geometry {
            if let Some(b) = &g.base_joints {
                p.base_joints = rows6("geometry.base_joints", b)?;
            }
            if let Some(b) = &g.platform_joints {
                p.platform_joints = rows6("geometry.platform_joints", b)?;
            }
            if let Some(h) = &g.home_pose {
                if h.len() != 6 {
                    return Err(Error::parameter(
                        "geometry.home_pose",
                        format!(
                            "expected 6 numbers [px, py, pz, roll, pitch, yaw], got {}",
                            h.len()
                        ),
                    ));
                }
                finite("geometry.home_pose", h)?;
                p.home_pose = Vector6::from_column_slice(h);
            }
        }
        if let Some(b) = &f.platform {
            if let Some(m) = b.mass {
                p.mass = m;
            }
            if let Some(c) = &b.com {
                p.com = vec3("platform.com", c)?;
            }
            if let Some(i) = &b.inertia {
                p.inertia = matrix3("platform.inertia", i)?;
            }
        }
        if let Some(l) = &f.legs {
            let legs = &mut p.legs;
            let set = |dst: &mut f64, v: Option<f64>| {
                if let Some(v) = v {
                    *dst = v;
                }
            };
            set(&mut legs.lower_mass, l.lower_mass);
            set(&mut legs.lower_com, l.lower_com);
            set(&mut legs.lower_inertia, l.lower_inertia);
            set(&mut legs.upper_mass, l.upper_mass);
            set(&mut legs.upper_com, l.upper_com);
            set(&mut legs.upper_inertia, l.upper_inertia);
            set(&mut legs.viscous_friction, l.viscous_friction);
            if let Some(s) = &l.stroke {
                if s.len() != 2 {
                    return Err(Error::parameter(
                        "legs.stroke",
                        format!("expected [L_min, L_max], got {} numbers", s.len()),
                    ));
                }
                legs.stroke_min = s[0];
                legs.stroke_max = s[1];
            }
        }
        p.actuator = match &f.actuator {
            None => Actuator::Ideal,
            Some(a) => {
                let kind = a.kind.as_deref().unwrap_or(DC_MOTOR_KIND);
                match kind {
                    IDEAL_KIND => {
                        let extra = [
                            a.armature_resistance,
                            a.armature_inductance,
                            a.torque_constant,
                            a.back_emf_constant,
                            a.rotor_inertia,
                            a.rotor_damping,
                            a.screw_lead,
                            a.max_voltage,
                        ];
                        if extra.iter().any(Option::is_some) {
                            return Err(Error::parameter(
                                "actuator",
                                "an ideal actuator takes no motor parameters",
                            ));
                        }
                        Actuator::Ideal
                    }
                    DC_MOTOR_KIND => {
                        let Actuator::DcMotor(dm) = d.actuator else {
                            unreachable!("the default platform has DC motors")
                        };
                        Actuator::DcMotor(DcMotorParams {
                            armature_resistance: a
                                .armature_resistance
                                .unwrap_or(dm.armature_resistance),
                            armature_inductance: a
                                .armature_inductance
                                .unwrap_or(dm.armature_inductance),
                            torque_constant: a.torque_constant.unwrap_or(dm.torque_constant),
                            back_emf_constant: a.back_emf_constant.unwrap_or(dm.back_emf_constant),
                            rotor_inertia: a.rotor_inertia.unwrap_or(dm.rotor_inertia),
                            rotor_damping: a.rotor_damping.unwrap_or(dm.rotor_damping),
                            screw_lead: a.screw_lead.unwrap_or(dm.screw_lead),
                            max_voltage: a.max_voltage.unwrap_or(dm.max_voltage),
                        })
                    }
                    other => {
                        return Err(Error::parameter(
                            "actuator.kind",
                            format!(
                            "unknown kind {other:?}; expected {DC_MOTOR_KIND:?} or {IDEAL_KIND:?}"
                        ),
                        ))
                    }
                }
            }
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks that every parameter is finite and physically possible; the error names the key.
    pub fn validate(&self) -> Result<()> {
        finite("gravity", self.gravity.as_slice())?;
        for (key, joints) in [
            ("geometry.base_joints", &self.base_joints),
            ("geometry.platform_joints", &self.platform_joints),
        ] {
            for (i, j) in joints.iter().enumerate() {
                finite(&format!("{key}[{i}]"), j.as_slice())?;
            }
            for i in 0..6 {
                for k in (i + 1)..6 {
                    if (joints[i] - joints[k]).norm() < 1e-9 {
                        return Err(Error::parameter(
                            key,
                            format!("joints {} and {} coincide", i + 1, k + 1),
                        ));
                    }
                }
            }
        }
        finite("geometry.home_pose", self.home_pose.as_slice())?;
        if self.home_pose[4].cos().abs() < 1e-6 {
            return Err(Error::parameter(
                "geometry.home_pose",
                "pitch of ±90° is singular for Z-Y-X angles",
            ));
        }
        scalar("platform.mass", self.mass, 0.0, true)?;
        finite("platform.com", self.com.as_slice())?;
        check_inertia("platform.inertia", &self.inertia)?;
        let l = &self.legs;
        scalar("legs.lower_mass", l.lower_mass, 0.0, false)?;
        scalar("legs.lower_com", l.lower_com, 0.0, false)?;
        scalar("legs.lower_inertia", l.lower_inertia, 0.0, false)?;
        scalar("legs.upper_mass", l.upper_mass, 0.0, false)?;
        scalar("legs.upper_com", l.upper_com, 0.0, false)?;
        scalar("legs.upper_inertia", l.upper_inertia, 0.0, false)?;
        scalar("legs.viscous_friction", l.viscous_friction, 0.0, false)?;
        scalar("legs.stroke", l.stroke_min, 0.0, true)?;
        if !(l.stroke_max.is_finite() && l.stroke_min < l.stroke_max) {
            return Err(Error::parameter(
                "legs.stroke",
                format!(
                    "L_min = {} must be less than L_max = {}",
                    l.stroke_min, l.stroke_max
                ),
            ));
        }
        if let Actuator::DcMotor(m) = &self.actuator {
            scalar(
                "actuator.armature_resistance",
                m.armature_resistance,
                0.0,
                true,
            )?;
            scalar(
                "actuator.armature_inductance",
                m.armature_inductance,
                0.0,
                true,
            )?;
            scalar("actuator.torque_constant", m.torque_constant, 0.0, true)?;
            scalar("actuator.back_emf_constant", m.back_emf_constant, 0.0, true)?;
            scalar("actuator.rotor_inertia", m.rotor_inertia, 0.0, false)?;
            scalar("actuator.rotor_damping", m.rotor_damping, 0.0, false)?;
            scalar("actuator.screw_lead", m.screw_lead, 0.0, true)?;
            scalar("actuator.max_voltage", m.max_voltage, 0.0, true)?;
        }
        if self.platform_radius() <= 1e-9 {
            return Err(Error::parameter(
                "geometry.platform_joints",
                "all platform joints lie at T's origin",
            ));
        }
        // The home pose must be reachable and must not be singular.
        let home = crate::kinematics::Pose::from_vector(&self.home_pose);
        let legs = self.inverse_kinematics(&home).map_err(|e| {
            Error::parameter("geometry.home_pose", format!("not a valid pose: {e}"))
        })?;
        for (i, len) in legs.length.iter().enumerate() {
            if *len < l.stroke_min || *len > l.stroke_max {
                return Err(Error::parameter(
                    "geometry.home_pose",
                    format!(
                        "leg {} is {len:.6} m long at home, outside legs.stroke [{}, {}] m",
                        i + 1,
                        l.stroke_min,
                        l.stroke_max
                    ),
                ));
            }
        }
        let kappa = self.condition_number_of(&legs);
        if kappa.is_nan() || kappa >= 1e6 {
            return Err(Error::parameter(
                "geometry",
                format!("the home pose is singular (scaled condition number {kappa:.3e})"),
            ));
        }
        Ok(())
    }

    /// Platform radius `ℓ`: mean distance of the platform joints from T's origin, m.
    pub fn platform_radius(&self) -> f64 {
        self.platform_joints.iter().map(|p| p.norm()).sum::<f64>() / 6.0
    }

    /// The home pose as position and rotation.
    pub fn home(&self) -> crate::kinematics::Pose {
        crate::kinematics::Pose::from_vector(&self.home_pose)
    }

    /// The reflected rotor inertia `J_r` (kg), zero for ideal actuators.
    pub fn reflected_inertia(&self) -> f64 {
        match &self.actuator {
            Actuator::Ideal => 0.0,
            Actuator::DcMotor(m) => m.reflected_inertia(),
        }
    }

    /// The same platform with ideal force actuators.
    pub fn with_ideal_actuators(&self) -> Self {
        Platform {
            actuator: Actuator::Ideal,
            ..self.clone()
        }
    }

    /// The same platform with massless legs (all four leg mass properties zero).
    pub fn with_massless_legs(&self) -> Self {
        let mut p = self.clone();
        p.legs.lower_mass = 0.0;
        p.legs.upper_mass = 0.0;
        p.legs.lower_inertia = 0.0;
        p.legs.upper_inertia = 0.0;
        p
    }
}

fn check_inertia(key: &str, i: &Matrix3<f64>) -> Result<()> {
    if (i - i.transpose()).norm() > 1e-12 * (1.0 + i.norm()) {
        return Err(Error::parameter(key, "inertia must be symmetric"));
    }
    let eig = i.symmetric_eigenvalues();
    let (mut e0, mut e1, mut e2) = (eig[0], eig[1], eig[2]);
    if e0 > e1 {
        std::mem::swap(&mut e0, &mut e1);
    }
    if e1 > e2 {
        std::mem::swap(&mut e1, &mut e2);
    }
    if e0 > e1 {
        std::mem::swap(&mut e0, &mut e1);
    }
    if e0 <= 0.0 {
        return Err(Error::parameter(
            key,
            format!("inertia must be positive definite (smallest principal moment {e0:.3e})"),
        ));
    }
    // A rigid body's principal moments satisfy the triangle inequality.
    if e2 > (e0 + e1) * (1.0 + 1e-9) {
        return Err(Error::parameter(
            key,
            format!(
                "principal moments {e0:.3e}, {e1:.3e}, {e2:.3e} violate the triangle inequality"
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_geometry_gives_the_paper_home_pose() {
        let p = Platform::default();
        p.validate().unwrap();
        let ap = default_platform_angle(0.1, 0.08, 0.21, 0.22).to_degrees();
        assert!((ap - 9.134712).abs() < 1e-6, "{ap}");
        let legs = p.inverse_kinematics(&p.home()).unwrap();
        for len in legs.length.iter() {
            assert!((len - 0.22).abs() < 1e-12);
        }
    }

    #[test]
    fn toml_and_json_round_trip_exactly() {
        let p = Platform::default();
        assert_eq!(Platform::from_toml_str(&p.to_toml_string()).unwrap(), p);
        assert_eq!(Platform::from_json_str(&p.to_json_string()).unwrap(), p);
        let ideal = p.with_ideal_actuators();
        assert_eq!(
            Platform::from_toml_str(&ideal.to_toml_string()).unwrap(),
            ideal
        );
    }

    #[test]
    fn missing_keys_take_defaults_and_missing_actuator_is_ideal() {
        let p = Platform::from_toml_str("[platform]\nmass = 2.0\n").unwrap();
        assert_eq!(p.mass, 2.0);
        assert_eq!(p.legs, Platform::default().legs);
        assert_eq!(p.actuator, Actuator::Ideal);
    }

    fn key_of(text: &str) -> String {
        match Platform::from_toml_str(text) {
            Err(Error::Parameter { key, .. }) => key,
            other => panic!("expected a parameter error, got {other:?}"),
        }
    }

    #[test]
    fn bad_values_are_refused_naming_the_key() {
        assert_eq!(key_of("[platform]\nmass = -1.0"), "platform.mass");
        assert!(key_of("[legs]\nbogus = 1").starts_with("legs"));
        assert_eq!(key_of("[legs]\nstroke = [0.3, 0.2]"), "legs.stroke");
        assert_eq!(
            key_of("[platform]\ninertia = [[1.0,0,0],[0,-1.0,0],[0,0,1.0]]"),
            "platform.inertia"
        );
        let mut rows = String::from("[geometry]\nbase_joints = [");
        for _ in 0..6 {
            rows.push_str("[0.1, 0.0, 0.0],");
        }
        rows.push(']');
        assert_eq!(key_of(&rows), "geometry.base_joints");
        assert_eq!(
            key_of("[actuator]\nscrew_lead = 0.0"),
            "actuator.screw_lead"
        );
        assert_eq!(key_of("[actuator]\nkind = \"hydraulic\""), "actuator.kind");
        assert_eq!(key_of("gravity = [0.0, 1.0]"), "gravity");
        assert_eq!(key_of("[platform]\nmass = \"heavy\""), "platform.mass");
    }
}
