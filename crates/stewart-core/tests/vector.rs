//! The vector of plants against lone plants, bit for bit, and the learning tasks on it.

mod common;

use nalgebra::{Matrix3, Vector3, Vector6};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use stewart_core::learning::{Randomization, Reference, Reward, TaskOutputs, OBSERVATION_SIZE};
use stewart_core::vector::{Buffers, Member};
use stewart_core::*;

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// Member `i`'s recipe: alternate actuators, a perturbed platform, noisy sensors with their
/// own seed, a disturbance on some, PD+ on Case 2 on two of three.
fn recipe(i: usize) -> (Platform, RunOptions, Option<PdPlus>, Trajectory) {
    let nominal = if i % 2 == 0 {
        Platform::default().with_ideal_actuators()
    } else {
        Platform::default()
    };
    let spec: PerturbationSpec = [(
        "platform.mass".to_string(),
        Perturbation {
            spread: Spread::Relative(0.1),
            distribution: Distribution::Uniform,
        },
    )]
    .into_iter()
    .collect();
    let platform = nominal.perturbed(i as u64, &spec).unwrap();
    let mut options = RunOptions::default();
    options.sensors.length_noise = 1e-6;
    options.sensors.rate_noise = 1e-5;
    options.sensors.seed = 100 + i as u64;
    if i % 3 == 1 {
        options.disturbance = Disturbance::step(0.01, Vector6::repeat(5.0)).unwrap();
    }
    let law = (i % 3 != 2).then(common::pdplus);
    let trajectory = Trajectory::case2_printed(&platform.home_pose);
    (platform, options, law, trajectory)
}

/// A lone plant driven as the vector drives its member.
struct Lone {
    plant: Plant,
    law: Option<PdPlus>,
    trajectory: Trajectory,
    measurement: Measurement,
    running: bool,
}

impl Lone {
    fn reference(&self) -> JointReference {
        self.plant
            .model()
            .joint_reference(&self.trajectory.sample(self.plant.time()))
            .unwrap()
    }
    fn step(&mut self, c: &Vector6<f64>) {
        if !self.running {
            return;
        }
        let r = self.reference();
        let u = match &mut self.law {
            Some(law) => self.plant.control(law, &self.measurement, &r).unwrap().0 + c,
            None => *c,
        };
        match self.plant.step(&u) {
            Ok(m) => self.measurement = m,
            Err(_) => self.running = false,
        }
    }
    fn reset(&mut self, pose: &Vector6<f64>) {
        if let Some(law) = &mut self.law {
            law.reset();
        }
        match self
            .plant
            .reset(&Pose::from_vector(pose), &Vector6::zeros())
        {
            Ok(m) => {
                self.measurement = m;
                self.running = true;
            }
            Err(_) => self.running = false,
        }
    }
}

fn build(n: usize, threads: usize) -> (PlantVector, Vec<Lone>) {
    let mut members = Vec::new();
    let mut lone = Vec::new();
    for i in 0..n {
        let (platform, options, law, trajectory) = recipe(i);
        let plant = Plant::new(platform, options).unwrap();
        let mut l = Lone {
            plant: plant.clone(),
            law: law.clone(),
            trajectory: trajectory.clone(),
            measurement: Measurement {
                time: 0.0,
                q: Vector6::zeros(),
                qd: Vector6::zeros(),
                pose: Pose::from_vector(&Vector6::zeros()),
                current: Vector6::zeros(),
                fk_iterations: 0,
            },
            running: true,
        };
        l.measurement = l.plant.measure().unwrap();
        lone.push(l);
        let law = law.map(|l| Box::new(l) as stewart_core::vector::Law);
        members.push(Member::new(plant, law, trajectory).unwrap());
    }
    (
        PlantVector::new(members)
            .unwrap()
            .with_threads(threads)
            .unwrap(),
        lone,
    )
}

fn assert_rows_equal(b: &Buffers, v: &PlantVector, lone: &[Lone]) {
    for (i, l) in lone.iter().enumerate() {
        let r = 6 * i..6 * i + 6;
        assert_eq!(
            &b.q[r.clone()],
            l.measurement.q.as_slice(),
            "q of plant {i}"
        );
        assert_eq!(
            &b.qd[r.clone()],
            l.measurement.qd.as_slice(),
            "qd of plant {i}"
        );
        assert_eq!(
            &b.current[r.clone()],
            l.measurement.current.as_slice(),
            "current of plant {i}"
        );
        assert_eq!(
            &b.pose[r.clone()],
            l.measurement.pose.to_vector().as_slice(),
            "pose of plant {i}"
        );
        assert_eq!(&b.twist[r], l.plant.state().twist.as_slice());
        assert_eq!(b.time[i], l.plant.time());
        assert_eq!(b.status[i] == 0, l.running, "status of plant {i}");
        assert_eq!(v.members()[i].plant().state(), l.plant.state(), "state {i}");
    }
}

/// Plant `i` of a vector is a lone plant with the same inputs, bit for bit, for any number of
/// threads and any mix of resets (reachable and not), with events stopping single members.
#[test]
fn each_member_is_a_lone_plant_bit_for_bit_for_any_thread_count() {
    let n = 7;
    let mut reference: Option<Vec<Buffers>> = None;
    for threads in [1, 2, 3] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut v, mut lone) = build(n, threads);
        assert_eq!(v.threads(), threads);
        let mut b = Buffers::new(n);
        v.read(&mut b.outputs()).unwrap();
        let mut history = Vec::new();
        for tick in 0..300 {
            if tick % 25 == 10 {
                // Reset a random subset, one of them (sometimes) to an unreachable pose.
                let indices: Vec<usize> = (0..n).filter(|_| rng.next_u64() % 3 == 0).collect();
                let mut poses = Vec::new();
                for &i in &indices {
                    let mut x = lone[i].plant.platform().home_pose;
                    x[0] += 0.01 * (unit(&mut rng) - 0.5);
                    if rng.next_u64() % 5 == 0 {
                        x[2] += 1.0; // far out of the stroke
                    }
                    poses.extend_from_slice(x.as_slice());
                    lone[i].reset(&x);
                }
                v.reset(&indices, Some(&poses), None, &mut b.outputs())
                    .unwrap();
            }
            let mut commands = vec![0.0; 6 * n];
            for (i, l) in lone.iter().enumerate() {
                let hold = l.law.is_none().then(|| {
                    l.plant
                        .platform()
                        .joint_dynamics(&l.plant.platform().home())
                        .unwrap()
                        .gravity
                });
                for k in 0..6 {
                    // A member without a law is pushed hard sometimes (an event).
                    let push = if i == 2 && tick > 150 { 400.0 } else { 0.0 };
                    commands[6 * i + k] =
                        hold.map_or(0.0, |h| h[k]) + 20.0 * (unit(&mut rng) - 0.5) + push;
                }
            }
            for (i, l) in lone.iter_mut().enumerate() {
                l.step(&Vector6::from_column_slice(&commands[6 * i..6 * i + 6]));
            }
            v.step(&commands, &mut b.outputs()).unwrap();
            assert_rows_equal(&b, &v, &lone);
            history.push(b.clone());
        }
        // Some members stopped, some ran to the end: an event marks only its own member.
        let stopped = b.status.iter().filter(|&&s| s != 0).count();
        assert!(stopped >= 1 && stopped < n, "statuses {:?}", b.status);
        match &reference {
            None => reference = Some(history),
            Some(r) => assert!(*r == history, "{threads} threads differ from 1"),
        }
    }
}

/// A non-finite command is refused, naming the plant and the entry, and nothing is stepped;
/// an index out of range is refused and nothing is reset.
#[test]
fn bad_commands_and_indices_are_refused_before_anything_moves() {
    let (mut v, _) = build(3, 2);
    let mut b = Buffers::new(3);
    v.step(&[0.0; 18], &mut b.outputs()).unwrap();
    let before: Vec<PlantState> = v.members().iter().map(|m| *m.plant().state()).collect();
    let mut c = [0.0; 18];
    c[6 * 2 + 4] = f64::NAN;
    let e = v.step(&c, &mut b.outputs()).unwrap_err().to_string();
    assert!(e.contains("plant 2") && e.contains("entry 4"), "{e}");
    let e = v
        .reset(&[1, 3], None, None, &mut b.outputs())
        .unwrap_err()
        .to_string();
    assert!(e.contains('3') && e.contains("out of range"), "{e}");
    let e = v.step(&[0.0; 12], &mut b.outputs()).unwrap_err();
    assert!(e.to_string().contains("18"), "{e}");
    let after: Vec<PlantState> = v.members().iter().map(|m| *m.plant().state()).collect();
    assert_eq!(before, after);
}

fn task(reference: Reference) -> Task {
    Task {
        reference,
        randomization: Randomization {
            spec: [(
                "platform.mass".to_string(),
                Perturbation {
                    spread: Spread::Relative(0.2),
                    distribution: Distribution::Uniform,
                },
            )]
            .into_iter()
            .collect(),
            payload_mass: [0.0, 2.0],
            command_delay: [0, 2],
            start_offset: Vector6::repeat(1e-3),
        },
        reward: Reward::default(),
        action_scale: Vector6::repeat(50.0),
        horizon: 40,
    }
}

struct TaskBuffers {
    plant: Buffers,
    obs: Vec<f64>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

impl TaskBuffers {
    fn new(n: usize) -> Self {
        TaskBuffers {
            plant: Buffers::new(n),
            obs: vec![0.0; OBSERVATION_SIZE * n],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
        }
    }
    fn outputs(&mut self) -> TaskOutputs<'_> {
        TaskOutputs {
            plant: self.plant.outputs(),
            observation: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
        }
    }
    #[allow(clippy::type_complexity)]
    fn row(&self) -> (Vec<f64>, Vec<f64>, Vec<bool>, Vec<bool>, Vec<f64>) {
        (
            self.obs.clone(),
            self.reward.clone(),
            self.terminated.clone(),
            self.truncated.clone(),
            self.plant.time.clone(),
        )
    }
}

fn task_vector(n: usize, threads: usize, reference: Reference) -> TaskVector {
    let bases = vec![Platform::default().with_ideal_actuators(); n];
    let laws = (0..n)
        .map(|_| Some(Box::new(common::pdplus()) as stewart_core::vector::Law))
        .collect();
    TaskVector::new(bases, RunOptions::default(), laws, task(reference), threads).unwrap()
}

/// Episodes are reproducible from the seeds whatever the thread count, differ between seeds,
/// and autoreset at the step after one ends (time back to 0, zero reward).
#[test]
fn task_episodes_are_reproducible_and_autoreset_at_the_next_step() {
    let n = 5;
    let run = |threads: usize, seed: u64| {
        let mut t = task_vector(
            n,
            threads,
            Reference::RandomSine {
                amplitude: Vector6::new(0.01, 0.01, 0.01, 0.03, 0.03, 0.03),
                frequency: [0.2, 1.0],
            },
        );
        let mut b = TaskBuffers::new(n);
        let seeds: Vec<u64> = (0..n as u64).map(|i| seed * 1000 + i).collect();
        t.reset(&(0..n).collect::<Vec<_>>(), &seeds, &mut b.outputs())
            .unwrap();
        let mut rows = vec![b.row()];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut autoresets = 0;
        for _ in 0..100 {
            let ended: Vec<bool> = (0..n).map(|i| t.ended(i)).collect();
            let a: Vec<f64> = (0..6 * n).map(|_| 2.0 * unit(&mut rng) - 1.0).collect();
            t.step(&a, &mut b.outputs()).unwrap();
            for (i, &was_ended) in ended.iter().enumerate() {
                if was_ended {
                    autoresets += 1;
                    assert_eq!(b.plant.time[i], 0.0);
                    assert_eq!(b.reward[i], 0.0);
                    assert!(!b.terminated[i] && !b.truncated[i]);
                } else {
                    assert!(b.plant.time[i] > 0.0);
                }
            }
            rows.push(b.row());
        }
        assert!(
            autoresets >= n,
            "horizon 40 over 100 steps: each member autoresets"
        );
        rows
    };
    let a = run(1, 1);
    assert!(a == run(2, 1), "threads change the episodes");
    assert!(a != run(1, 2), "the seed changes nothing");
}

/// The set-point task with a payload the model does not know: PD+ alone leaves an error
/// (the reward is below the ideal 0), a run without payload reaches a smaller one.
#[test]
fn the_observation_is_the_tracking_error_against_the_reference() {
    let n = 2;
    let mut t = task_vector(
        n,
        1,
        Reference::SetPoint {
            offset: Vector6::repeat(0.005),
        },
    );
    let mut b = TaskBuffers::new(n);
    t.reset(&[0, 1], &[4, 5], &mut b.outputs()).unwrap();
    for _ in 0..10 {
        t.step(&[0.0; 12], &mut b.outputs()).unwrap();
        for i in 0..n {
            let m = &t.vector().members()[i];
            let e = m.measurement().q - m.reference().q;
            assert_eq!(
                &b.obs[OBSERVATION_SIZE * i..OBSERVATION_SIZE * i + 6],
                e.as_slice()
            );
            let w = Reward::default();
            let ed = m.measurement().qd - m.reference().qd;
            let r = -(e.norm_squared() / (w.position_scale * w.position_scale)
                + w.velocity_weight * ed.norm_squared() / (w.velocity_scale * w.velocity_scale))
                / 6.0;
            assert_eq!(b.reward[i], r);
        }
    }
    let e = t.episode(0).unwrap();
    assert!(e.payload_mass >= 0.0 && e.payload_mass < 2.0);
    assert!(e.command_delay <= 2);
}

/// A task's member is the lone member its episode describes (the drawn platform under the
/// nominal model, sensors and delay, start, reference), stepped alone with the same clipped
/// and scaled actions, bit for bit: the task lends its members workspaces and computes the
/// joint reference once for members in step on one nominal platform, and neither changes a
/// bit of the states, the observations or the rewards. Members on two nominal platforms
/// (ideal actuators, DC motors) in runs of different lengths, more members than one piece
/// of the parallel work takes, autoresets at different ticks (horizon 40, some members
/// reset by hand).
#[test]
fn a_task_member_is_the_lone_member_of_its_episode_bit_for_bit() {
    let ideal = Platform::default().with_ideal_actuators();
    let dc = Platform::default();
    let bases: Vec<Platform> = (0..70)
        .map(|i| if i % 7 < 5 { ideal.clone() } else { dc.clone() })
        .collect();
    let n = bases.len();
    let laws = (0..n)
        .map(|_| Some(Box::new(common::pdplus()) as stewart_core::vector::Law))
        .collect();
    let task = task(Reference::Case2);
    let mut t =
        TaskVector::new(bases.clone(), RunOptions::default(), laws, task.clone(), 2).unwrap();
    let mut b = TaskBuffers::new(n);
    let all: Vec<usize> = (0..n).collect();
    t.reset(&all, &(0..n as u64).collect::<Vec<_>>(), &mut b.outputs())
        .unwrap();
    // The lone member of member i's present episode.
    let lone = |t: &TaskVector, i: usize| -> Member {
        let e = t.episode(i).unwrap();
        let base = &bases[i];
        let mut platform = base.perturbed(e.seed, &task.randomization.spec).unwrap();
        if e.payload_mass > 0.0 {
            platform = platform
                .with_payload(e.payload_mass, &Vector3::zeros(), &Matrix3::zeros())
                .unwrap();
        }
        let mut options = RunOptions::default();
        options.sensors.seed = e.seed;
        options.command_delay = e.command_delay;
        let mut plant = Plant::new(platform, options).unwrap();
        plant.set_model(Some(base.clone())).unwrap();
        let law = Some(Box::new(common::pdplus()) as stewart_core::vector::Law);
        let mut m = Member::new(plant, law, e.trajectory.clone()).unwrap();
        m.reset(&e.start, &Vector6::zeros());
        m
    };
    let mut lones: Vec<Member> = (0..n).map(|i| lone(&t, i)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for k in 0..100 {
        if k == 17 {
            // A few members start over by hand, out of step with the others.
            t.reset(&[3, 4, 60], &[1000, 1001, 1002], &mut b.outputs())
                .unwrap();
            for i in [3, 4, 60] {
                lones[i] = lone(&t, i);
            }
        }
        let ended: Vec<bool> = (0..n).map(|i| t.ended(i)).collect();
        let a: Vec<f64> = (0..6 * n).map(|_| 2.4 * unit(&mut rng) - 1.2).collect();
        t.step(&a, &mut b.outputs()).unwrap();
        for i in 0..n {
            if ended[i] {
                lones[i] = lone(&t, i);
            } else {
                let act = Vector6::from_column_slice(&a[6 * i..6 * i + 6])
                    .map(|x| x.clamp(-1.0, 1.0))
                    .component_mul(&task.action_scale);
                lones[i].step(&act);
            }
            let (m, l) = (&t.vector().members()[i], &lones[i]);
            assert_eq!(m.plant().state(), l.plant().state(), "state of {i} at {k}");
            assert_eq!(
                m.measurement(),
                l.measurement(),
                "measurement of {i} at {k}"
            );
            assert_eq!(m.reference(), l.reference(), "reference of {i} at {k}");
            assert_eq!(m.status(), l.status(), "status of {i} at {k}");
            let e = l.measurement().q - l.reference().q;
            assert_eq!(
                &b.obs[OBSERVATION_SIZE * i..OBSERVATION_SIZE * i + 6],
                e.as_slice()
            );
        }
    }
}

/// A plant that borrows workspaces for every call (`Plant::lend` before, `Plant::take_back`
/// after), the workspaces dirtied by another plant in between, is the plant that keeps its
/// own, bit for bit: commands and states, with the pose estimated from noisy legs (the
/// controller's model computed elsewhere than at the state) or true, with a model of its own
/// or not, DC motors and ideal actuators, and the model at the state carried over between the
/// law and the step.
#[test]
fn a_plant_on_lent_workspaces_is_the_same_plant_bit_for_bit() {
    for nominal in [
        Platform::default().with_ideal_actuators(),
        Platform::default(),
    ] {
        for (estimate, own_model) in [(false, false), (false, true), (true, false), (true, true)] {
            let mut options = RunOptions::default();
            options.sensors.length_noise = 1e-6;
            options.sensors.estimate_pose = estimate;
            options.sensors.seed = 5;
            let mut own = Plant::new(nominal.clone(), options.clone()).unwrap();
            let model = nominal
                .with_payload(0.5, &Vector3::zeros(), &Matrix3::zeros())
                .unwrap();
            if own_model {
                own.set_model(Some(model)).unwrap();
            }
            let mut lent = own.clone();
            // Another plant, elsewhere, that dirties the workspaces between the calls.
            let mut other = Plant::new(nominal.clone(), RunOptions::default()).unwrap();
            let trajectory = Trajectory::case2_printed(&nominal.home_pose);
            let (mut law_a, mut law_b) = (common::pdplus(), common::pdplus());
            let (mut ws, mut spare) = (plant::Workspaces::new(), plant::Workspaces::new());
            let (mut ma, mut mb) = (own.measure().unwrap(), lent.measure().unwrap());
            for k in 0..60 {
                let r = own
                    .model()
                    .joint_reference(&trajectory.sample(own.time()))
                    .unwrap();
                let (ua, va) = own.control(&mut law_a, &ma, &r).unwrap();
                lent.lend(&mut ws);
                let (ub, vb) = lent.control(&mut law_b, &mb, &r).unwrap();
                lent.take_back(&mut ws);
                assert_eq!(ua, ub, "command at {k}");
                assert_eq!(va.to_bits(), vb.to_bits(), "Lyapunov function at {k}");
                assert_eq!(lent.control_command(&mut law_b, &mb, &r).unwrap(), ub);
                other.lend(&mut ws);
                other.reset(&nominal.home(), &Vector6::zeros()).unwrap();
                other.step(&Vector6::repeat(k as f64)).unwrap();
                other.take_back(&mut ws);
                // Every other tick on the other set of workspaces.
                let w = if k % 2 == 0 { &mut ws } else { &mut spare };
                ma = own.step(&ua).unwrap();
                lent.lend(w);
                mb = lent.step(&ub).unwrap();
                lent.take_back(w);
                assert_eq!(ma, mb, "measurement at {k}");
                assert_eq!(own.state(), lent.state(), "state at {k}");
                assert_eq!(own.legs(), lent.legs(), "legs at {k}");
            }
        }
    }
}
