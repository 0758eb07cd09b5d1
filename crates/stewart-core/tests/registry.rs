//! The registries of laws and trajectory kinds (src/control/registry.rs): a law written
//! outside the core plugs into the loop, the parameter tables and the serde bytes with no
//! other change; every registered law and kind round-trips through its bytes exactly.

use nalgebra::Vector6;
use serde::{Deserialize, Serialize};
use serde_json::json;
use stewart_core::registry::{from_bytes, to_bytes, Law, LawEntry, Param, ParamDefault, Shape};
use stewart_core::*;

/// A toy law: PD with gravity compensation written again, with one gain a damping ratio,
/// and a count of the commands it gave (state that must travel in its bytes).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Toy {
    kp: Vector6<f64>,
    kd: Vector6<f64>,
    #[serde(default)]
    commands: usize,
}

impl Controller for Toy {
    fn name(&self) -> &'static str {
        "toy"
    }
    fn force(&mut self, input: &ControlInput) -> Vector6<f64> {
        let e = input.q - input.reference.q;
        input.model.gravity - self.kp.component_mul(&e) - self.kd.component_mul(&input.qd)
    }
    fn lyapunov(&self, _input: &ControlInput) -> f64 {
        f64::NAN
    }
    fn force_limit(&self) -> Option<f64> {
        None
    }
    fn command(&mut self, input: &ControlInput) -> Vector6<f64> {
        self.commands += 1;
        self.force(input)
    }
}

impl Law for Toy {
    const NAME: &'static str = "toy";
    const LABEL: &'static str = "toy PD";
    const SUMMARY: &'static str = "u = G_q − K_p e − K_d q̇";
    const PARAMS: &'static [Param] = &[
        Param::required("kp", "N/m", Shape::PerLeg, "stiffness"),
        Param::with_default(
            "kd",
            "N s/m",
            Shape::PerLeg,
            ParamDefault::Number(100.0),
            "damping",
        ),
    ];
    fn check(&self) -> Result<()> {
        match self
            .kp
            .iter()
            .chain(self.kd.iter())
            .find(|x| x.is_nan() || **x <= 0.0)
        {
            None => Ok(()),
            Some(x) => Err(Error::InvalidInput {
                name: "kp".into(),
                reason: format!("{x} is not positive"),
            }),
        }
    }
}

fn run(law: &mut dyn Controller, trajectory: &Trajectory) -> SimResult {
    let p = Platform::default();
    let options = RunOptions {
        duration: 0.3,
        ..RunOptions::default()
    };
    simulate(&p, trajectory, law, &options, &mut |_| false, 0).unwrap()
}

#[test]
fn a_law_registered_from_outside_runs_builds_and_round_trips() {
    let entry = LawEntry::of::<Toy>();
    // Built from a serde table: a number per leg broadcast, the default filled in.
    let mut toy = entry.build(&json!({"kp": 4000.0})).unwrap();
    let want = Toy {
        kp: Vector6::repeat(4000.0),
        kd: Vector6::repeat(100.0),
        commands: 0,
    };
    assert_eq!(toy.downcast_ref::<Toy>(), Some(&want));
    // Unknown, missing and bad parameters are refused, naming them.
    let name = |r: Result<AnyLaw>| match r {
        Err(Error::InvalidInput { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    assert_eq!(name(entry.build(&json!({"kp": 1.0, "ki": 2.0}))), "ki");
    assert_eq!(name(entry.build(&json!({"kd": 1.0}))), "kp");
    assert_eq!(name(entry.build(&json!({"kp": [1.0, 2.0]}))), "kp");
    assert_eq!(name(entry.build(&json!({"kp": -1.0}))), "kp");
    // It runs in the loop exactly as the registered PD + gravity law with the same gains.
    let home = Platform::default().home_pose;
    let target = home + Vector6::new(0.01, 0.0, 0.01, 0.0, 0.02, 0.0);
    let traj = Trajectory::kane(home, target, 0.0, 0.2).unwrap();
    let mut pd = law_entry("pd_gravity")
        .unwrap()
        .build(&json!({"kp": 4000.0, "kd": 100.0}))
        .unwrap();
    let a = run(toy.controller_mut(), &traj);
    let b = run(pd.controller_mut(), &traj);
    assert_eq!(a.pose, b.pose);
    assert_eq!(a.force, b.force);
    // Its state travels in its bytes.
    let ticks = toy.downcast_ref::<Toy>().unwrap().commands;
    assert!(ticks > 0);
    let back = entry.restore(&toy.to_bytes()).unwrap();
    assert_eq!(back, toy);
    assert_eq!(back.downcast_ref::<Toy>().unwrap().commands, ticks);
    // Bytes of another law are refused.
    assert!(entry.restore(&pd.to_bytes()).is_err());
    assert!(LawEntry::of::<PdGravity>()
        .restore(&toy.to_bytes())
        .is_err());
}

#[test]
fn every_registered_law_names_itself_and_round_trips_through_its_bytes() {
    for e in LAWS {
        assert_eq!(law_entry(e.name).unwrap().name, e.name);
        let law = match e.tuned(4000.0, 150.0, 1.5) {
            Some(l) => l.unwrap(),
            // A law without gains: its required parameters of each shape.
            None => {
                let mut table = serde_json::Map::new();
                for p in e
                    .params
                    .iter()
                    .filter(|p| p.default == ParamDefault::Required)
                {
                    let v = match p.shape {
                        Shape::Rows => json!(vec![[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]; 3]),
                        _ => json!(0.5),
                    };
                    table.insert(p.name.into(), v);
                }
                e.build(&serde_json::Value::Object(table)).unwrap()
            }
        };
        assert_eq!(law.name(), e.name);
        let back = restore_law(&law.to_bytes()).unwrap();
        assert_eq!(back, law, "{}", e.name);
        assert_eq!(back.to_json(), law.to_json());
        // Every parameter appears in the law's serde table under its registry name.
        let json = law.to_json();
        for p in e.params {
            assert!(json.get(p.name).is_some(), "{}.{}", e.name, p.name);
        }
    }
    assert!(law_entry("no_such_law").is_err());
    assert!(restore_law(b"not cbor").is_err());
}

#[test]
fn every_trajectory_kind_builds_and_round_trips_through_its_bytes() {
    let home = Platform::default().home_pose;
    let pose = |d: f64| (home + Vector6::repeat(d)).as_slice().to_vec();
    let rows = |d: f64| json!([pose(0.0), pose(d), pose(2.0 * d)]);
    let params = |name: &str| match name {
        "hold" => json!({"pose": pose(0.01)}),
        "kane" => json!({"start": pose(0.0), "end": pose(0.01), "tf": 2.0}),
        "ramp_sine" => json!({"base": pose(0.0), "a": pose(0.0), "b": pose(0.001)}),
        "per_axis_sine" => json!({"amplitude": 0.01, "frequency": [0.5, 1.0, 1.5, 2.0, 0.0, 3.0]}),
        "sampled" => json!({"times": [0.0, 0.5, 1.0], "poses": rows(0.01)}),
        "hermite" => json!({"times": [0.0, 0.5, 1.0], "poses": rows(0.01), "rates": rows(0.02)}),
        "sum" => json!({"terms": [
            serde_json::to_value(Trajectory::Hold(home)).unwrap(),
            serde_json::to_value(Trajectory::case2_printed(&Vector6::zeros())).unwrap(),
        ]}),
        "sequence" => json!({"segments": [
            serde_json::to_value(Trajectory::Hold(home)).unwrap(),
            serde_json::to_value(Trajectory::kane(home, home * 1.01, 0.5, 1.5).unwrap()).unwrap(),
        ], "switch_times": [0.5]}),
        "case2_printed" | "case2_kane" => json!({}),
        other => panic!("no test parameters for the trajectory kind {other:?}: add them here"),
    };
    for k in TRAJECTORIES {
        let t = trajectory_kind(k.name)
            .unwrap()
            .build(&params(k.name))
            .unwrap();
        let back: Trajectory = from_bytes("trajectory", &to_bytes(&t)).unwrap();
        let back = back.validated().unwrap();
        assert_eq!(back, t, "{}", k.name);
        for time in [0.0, 0.37, 0.5, 1.2] {
            assert_eq!(back.sample(time), t.sample(time));
        }
        // A missing required parameter is named.
        if let Some(p) = k
            .params
            .iter()
            .find(|p| p.default == ParamDefault::Required)
        {
            let err = k.build(&json!({})).unwrap_err();
            assert!(matches!(err, Error::InvalidInput { ref name, .. } if name == p.name));
        }
    }
    // The defaults are the constructors': kane from 0 to 1 s, ramp_sine at ω = π.
    let kane = trajectory_kind("kane")
        .unwrap()
        .build(&json!({"start": pose(0.0), "end": pose(0.01)}))
        .unwrap();
    assert_eq!(
        kane,
        Trajectory::kane(home, home + Vector6::repeat(0.01), 0.0, 1.0).unwrap()
    );
    // A value read back is checked as its constructor checks it.
    let bad = json!({"kane": {"start": pose(0.0), "end": pose(0.0), "t0": 1.0, "tf": 0.5}});
    let t: Trajectory = serde_json::from_value(bad).unwrap();
    assert!(t.validated().is_err());
}
