//! Learning tasks on a [`PlantVector`]: episodes drawn from a seed (the platform perturbed,
//! a payload, a command delay, the start pose, the reference), actions scaled into leg forces
//! (a residual on the members' law when they have one), the observation and the reward written
//! in place, termination on an event, truncation at the horizon, and autoreset at the next
//! step. The tasks, spaces and distributions are documented in docs/learning.md.

use nalgebra::{Matrix3, Vector3, Vector6};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};
use rayon::prelude::*;

use super::vector::{check_rows, Member, Outputs, PlantVector, SharedReference, Status, MIN_CHUNK};
use crate::control::trajectory::Trajectory;
use crate::error::{Error, Result};
use crate::model::perturb::PerturbationSpec;
use crate::model::platform::Platform;
use crate::simulation::plant::{Plant, RunOptions, Workspaces};

/// Entries of one member's observation: `e = q − q_d` (m), `ė = q̇ − q̇_d` (m/s),
/// `q_d − q_home` (m) and `q̇_d` (m/s), each per leg.
pub const OBSERVATION_SIZE: usize = 24;

/// The reference an episode tracks.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// Case 2's forced motion (the ramp and sine as printed) from the platform's home pose.
    Case2,
    /// A random smooth motion: per coordinate `x_k(t) = home_k + a_k sin(2π f_k t + φ_k)`
    /// with `a_k` uniform on `[0, amplitude_k]`, `f_k` uniform on `frequency` (Hz) and `φ_k`
    /// uniform on `[0, 2π)`.
    RandomSine {
        /// Largest amplitude per coordinate (m, rad).
        amplitude: Vector6<f64>,
        /// The range of the frequencies (Hz).
        frequency: [f64; 2],
    },
    /// A set point `home + o`, `o_k` uniform on `[−offset_k, offset_k]` (m, rad).
    SetPoint {
        /// Half-width of the set point's offset per coordinate (m, rad).
        offset: Vector6<f64>,
    },
}

/// What each episode draws, and from which distribution (all uniform).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Randomization {
    /// Parameter-file keys and their spreads ([`Platform::perturbed`], with the episode's
    /// seed); empty: the nominal platform.
    pub spec: PerturbationSpec,
    /// Payload mass range (kg), a point mass at the moving platform's frame origin that the
    /// controller's model does not know; `[0, 0]` for none.
    pub payload_mass: [f64; 2],
    /// Command delay range (control ticks, both ends included).
    pub command_delay: [usize; 2],
    /// Half-width of the start pose's offset from the reference's start per coordinate (m, rad).
    pub start_offset: Vector6<f64>,
}

/// The reward `r = −(|e|²/σ_q² + w_v |ė|²/σ_v² + w_a |a|²)/6`, minus `penalty` on the step an
/// event ends the episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reward {
    /// `σ_q` (m).
    pub position_scale: f64,
    /// `σ_v` (m/s).
    pub velocity_scale: f64,
    /// `w_v`.
    pub velocity_weight: f64,
    /// `w_a`, on the action in `[−1, 1]`.
    pub action_weight: f64,
    /// Subtracted when an event terminates the episode.
    pub penalty: f64,
}

impl Default for Reward {
    fn default() -> Self {
        Reward {
            position_scale: 1e-3,
            velocity_scale: 1e-2,
            velocity_weight: 0.1,
            action_weight: 0.01,
            penalty: 100.0,
        }
    }
}

/// A task: its reference, randomization, reward, action scale and horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The reference of each episode.
    pub reference: Reference,
    /// What each episode draws.
    pub randomization: Randomization,
    /// The reward's weights.
    pub reward: Reward,
    /// Leg force (N) of a unit action per leg; actions are clipped to `[−1, 1]` first.
    pub action_scale: Vector6<f64>,
    /// Episode length (control ticks) after which it is truncated.
    pub horizon: u64,
}

impl Task {
    /// Refuses a task whose numbers are out of range, naming the field.
    pub fn validate(&self) -> Result<()> {
        let r = &self.reward;
        for (name, v, positive) in [
            ("reward.position_scale", r.position_scale, true),
            ("reward.velocity_scale", r.velocity_scale, true),
            ("reward.velocity_weight", r.velocity_weight, false),
            ("reward.action_weight", r.action_weight, false),
            ("reward.penalty", r.penalty, false),
        ] {
            if !(v.is_finite() && (v > 0.0 || (!positive && v == 0.0))) {
                return Err(Error::input(
                    name,
                    format!(
                        "{v} must be finite and {}",
                        if positive { "positive" } else { "non-negative" }
                    ),
                ));
            }
        }
        crate::error::check_finite("action_scale", self.action_scale.as_slice())?;
        crate::error::check_finite(
            "randomization.start_offset",
            self.randomization.start_offset.as_slice(),
        )?;
        let [lo, hi] = self.randomization.payload_mass;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
            return Err(Error::input(
                "randomization.payload_mass",
                format!("[{lo}, {hi}] must be finite with 0 <= low <= high (kg)"),
            ));
        }
        let [dlo, dhi] = self.randomization.command_delay;
        if dlo > dhi || dhi > crate::simulation::plant::sensors::MAX_DELAY {
            return Err(Error::input(
                "randomization.command_delay",
                format!(
                    "[{dlo}, {dhi}] must have low <= high <= {}",
                    crate::simulation::plant::sensors::MAX_DELAY
                ),
            ));
        }
        match &self.reference {
            Reference::RandomSine {
                amplitude,
                frequency: [f0, f1],
            } => {
                crate::error::check_finite("reference.amplitude", amplitude.as_slice())?;
                if !(f0.is_finite() && f1.is_finite() && 0.0 <= *f0 && f0 <= f1) {
                    return Err(Error::input(
                        "reference.frequency",
                        format!("[{f0}, {f1}] must be finite with 0 <= low <= high (Hz)"),
                    ));
                }
            }
            Reference::SetPoint { offset } => {
                crate::error::check_finite("reference.offset", offset.as_slice())?
            }
            Reference::Case2 => {}
        }
        if self.horizon == 0 {
            return Err(Error::input("horizon", "must be at least one tick"));
        }
        Ok(())
    }
}

/// A uniform draw on `[0, 1)` from the top 53 bits (as [`Platform::perturbed`] draws).
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn between(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * unit(rng)
}

/// One episode's draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The seed of the platform's perturbation and of the sensors' noise.
    pub seed: u64,
    /// The payload (kg).
    pub payload_mass: f64,
    /// The command delay (ticks).
    pub command_delay: usize,
    /// The reference.
    pub trajectory: Trajectory,
    /// The start pose.
    pub start: Vector6<f64>,
}

impl Task {
    /// The next episode's draw from `rng`, around the nominal platform `base`; always the
    /// same numbers of the stream in the same order.
    pub fn draw(&self, base: &Platform, rng: &mut ChaCha8Rng) -> Result<Episode> {
        let seed = rng.next_u64();
        let r = &self.randomization;
        let payload_mass = between(rng, r.payload_mass[0], r.payload_mass[1]);
        let span = (r.command_delay[1] - r.command_delay[0]) as u64 + 1;
        let command_delay = r.command_delay[0] + (rng.next_u64() % span) as usize;
        let home = base.home_pose;
        let trajectory = match &self.reference {
            Reference::Case2 => Trajectory::case2_printed(&home),
            Reference::RandomSine {
                amplitude,
                frequency,
            } => {
                let mut a = Vector6::zeros();
                let mut f = Vector6::zeros();
                let mut phase = Vector6::zeros();
                for k in 0..6 {
                    a[k] = amplitude[k] * unit(rng);
                    f[k] = between(rng, frequency[0], frequency[1]);
                    phase[k] = std::f64::consts::TAU * unit(rng);
                }
                Trajectory::PerAxisSine {
                    offset: home,
                    amplitude: a,
                    frequency: f,
                    phase,
                }
            }
            Reference::SetPoint { offset } => {
                let mut target = home;
                for k in 0..6 {
                    target[k] += between(rng, -offset[k], offset[k]);
                }
                Trajectory::Hold(target)
            }
        };
        let mut start = trajectory.sample(0.0).pose;
        for k in 0..6 {
            start[k] += between(rng, -r.start_offset[k], r.start_offset[k]);
        }
        Ok(Episode {
            seed,
            payload_mass,
            command_delay,
            trajectory,
            start,
        })
    }
}

/// The per-member buffers of a task's step, beside the plant's [`Outputs`].
#[derive(Debug)]
pub struct TaskOutputs<'a> {
    /// The plants' rows.
    pub plant: Outputs<'a>,
    /// `(N, OBSERVATION_SIZE)` row-major.
    pub observation: &'a mut [f64],
    /// `(N,)`.
    pub reward: &'a mut [f64],
    /// `(N,)`: an event ended the episode.
    pub terminated: &'a mut [bool],
    /// `(N,)`: the horizon ended the episode.
    pub truncated: &'a mut [bool],
}

/// What a task keeps per member beside the plant.
#[derive(Debug)]
struct Slot {
    /// The nominal platform (the controller's model, and what episodes perturb).
    base: std::sync::Arc<Platform>,
    /// The nominal home legs (the observation's `q_home`).
    home_legs: Vector6<f64>,
    /// The member's stream, seeded at reset: every episode's draw comes from it.
    rng: ChaCha8Rng,
    /// The episode drawn last (`None` before the first reset).
    episode: Option<Episode>,
    /// The episode ended at the last step: the next step resets the member.
    done: bool,
    /// Whether the member takes part in the present call (reset or stepped).
    reset: bool,
    /// An episode that could not be drawn or built.
    error: Option<Error>,
}

/// A task on a vector of plants (see the module's documentation).
#[derive(Debug)]
pub struct TaskVector {
    vector: PlantVector,
    task: Task,
    options: RunOptions,
    slots: Vec<Slot>,
}

impl TaskVector {
    /// A task over members on the nominal platforms `bases` (one per member), the plants'
    /// options `options` (shared; the sensors' seed and the command delay are drawn per
    /// episode) and one optional law per member, stepped on `threads` threads (0: rayon's
    /// global pool). The members start at their home pose on the nominal platform; call
    /// [`TaskVector::reset`] with seeds first.
    pub fn new(
        bases: Vec<Platform>,
        options: RunOptions,
        laws: Vec<Option<super::vector::Law>>,
        task: Task,
        threads: usize,
    ) -> Result<Self> {
        task.validate()?;
        if laws.len() != bases.len() {
            return Err(Error::input(
                "laws",
                format!("{} laws for {} platforms", laws.len(), bases.len()),
            ));
        }
        let mut members = Vec::with_capacity(bases.len());
        let mut slots = Vec::with_capacity(bases.len());
        let mut last: Option<std::sync::Arc<Platform>> = None;
        for (i, (base, law)) in bases.into_iter().zip(laws).enumerate() {
            // Members on the same nominal platform share it (slots stay small: a step visits
            // every slot).
            let base = match last {
                Some(b) if *b == base => b,
                _ => std::sync::Arc::new(base),
            };
            last = Some(base.clone());
            let plant = Plant::new((*base).clone(), options.clone())?;
            let trajectory = Trajectory::Hold(base.home_pose);
            members.push(Member::new(plant, law, trajectory)?);
            slots.push(Slot {
                home_legs: base.inverse_kinematics(&base.home())?.length,
                base,
                rng: ChaCha8Rng::seed_from_u64(i as u64),
                episode: None,
                done: false,
                reset: false,
                error: None,
            });
        }
        Ok(TaskVector {
            vector: PlantVector::new(members)?.with_threads(threads)?,
            task,
            options,
            slots,
        })
    }

    /// The vector of plants.
    pub fn vector(&self) -> &PlantVector {
        &self.vector
    }
    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }
    /// The episode member `i` runs (`None` before its first reset).
    pub fn episode(&self, i: usize) -> Option<&Episode> {
        self.slots.get(i).and_then(|s| s.episode.as_ref())
    }
    /// Whether member `i`'s episode ended at the last step (the next step resets it).
    pub fn ended(&self, i: usize) -> bool {
        self.slots.get(i).is_some_and(|s| s.done)
    }

    /// Starts new episodes for the members `indices`, each member's stream seeded by its
    /// seed, and writes their rows of `out` (zero reward, not terminated or truncated unless
    /// the drawn start is unreachable, which terminates).
    pub fn reset(
        &mut self,
        indices: &[usize],
        seeds: &[u64],
        out: &mut TaskOutputs<'_>,
    ) -> Result<()> {
        self.check(out)?;
        self.vector.check_indices(indices)?;
        if seeds.len() != indices.len() {
            return Err(Error::input(
                "seeds",
                format!("{} seeds for {} indices", seeds.len(), indices.len()),
            ));
        }
        for s in &mut self.slots {
            s.reset = false;
        }
        for (&i, &seed) in indices.iter().zip(seeds) {
            let s = &mut self.slots[i];
            s.rng = ChaCha8Rng::seed_from_u64(seed);
            s.reset = true;
        }
        self.run(None, out)
    }

    fn check(&self, out: &TaskOutputs<'_>) -> Result<()> {
        let n = self.vector.len();
        for (name, len, want) in [
            ("observation", out.observation.len(), OBSERVATION_SIZE * n),
            ("reward", out.reward.len(), n),
            ("terminated", out.terminated.len(), n),
            ("truncated", out.truncated.len(), n),
        ] {
            if len != want {
                return Err(Error::input(
                    format!("outputs.{name}"),
                    format!("has {len} entries; {n} plants need {want}"),
                ));
            }
        }
        Ok(())
    }

    /// One step: members whose episode ended at the last step start a new one (their action
    /// is ignored: the next-step autoreset), the others act `actions` (`6 N` entries, clipped
    /// to `[−1, 1]`, scaled by the task's action scale and added to the law's command).
    /// Non-finite actions are refused, naming the plant, before anything is stepped.
    pub fn step(&mut self, actions: &[f64], out: &mut TaskOutputs<'_>) -> Result<()> {
        self.check(out)?;
        let n = self.vector.len();
        if actions.len() != 6 * n {
            return Err(Error::input(
                "actions",
                format!("has {} entries; {n} plants need {}", actions.len(), 6 * n),
            ));
        }
        check_rows("actions", actions, &[])?;
        self.run(Some(actions), out)
    }

    /// Resets the members marked in their slot (drawing their next episode) and, with
    /// `actions`, steps the others; writes the rows of `out` that changed.
    fn run(&mut self, actions: Option<&[f64]>, out: &mut TaskOutputs<'_>) -> Result<()> {
        let task = &self.task;
        let options = &self.options;
        let n = self.vector.len();
        let none;
        let actions_given = actions.is_some();
        let actions = match actions {
            Some(a) => a,
            None => {
                none = vec![0.0; 6 * n];
                &none[..]
            }
        };
        let slots = &mut self.slots;
        let plant = &mut out.plant;
        let failed = std::sync::atomic::AtomicBool::new(false);
        let failed = &failed;
        // Pieces of the work of `c` members, at least four a thread, at most MIN_CHUNK.
        let c = (n / (4 * self.vector.threads().max(1))).clamp(1, MIN_CHUNK);
        self.vector.with_pool(|members| {
            let rows = (
                plant.q.par_chunks_mut(6 * c),
                plant.qd.par_chunks_mut(6 * c),
                plant.current.par_chunks_mut(6 * c),
                plant.pose.par_chunks_mut(6 * c),
                plant.twist.par_chunks_mut(6 * c),
                plant.time.par_chunks_mut(c),
                plant.status.par_chunks_mut(c),
            )
                .into_par_iter();
            let task_rows = (
                actions.par_chunks(6 * c),
                out.observation.par_chunks_mut(OBSERVATION_SIZE * c),
                out.reward.par_chunks_mut(c),
                out.terminated.par_chunks_mut(c),
                out.truncated.par_chunks_mut(c),
            )
                .into_par_iter();
            members
                .par_chunks_mut(c)
                .zip(slots.par_chunks_mut(c))
                .zip(rows)
                .zip(task_rows)
                .for_each(|(((ms, ss), row), (a, obs, reward, term, trunc))| {
                    // A piece lends its workspaces to its members in turn and keeps the last
                    // joint reference it computed: members on one nominal platform, in step
                    // on one trajectory, compute it once.
                    let mut shared = SharedReference::default();
                    let mut ws = Workspaces::new();
                    let (q, qd, current, pose, twist, time, status) = row;
                    for j in 0..ms.len() {
                        let six = 6 * j..6 * j + 6;
                        let done = step_member(
                            task,
                            options,
                            actions_given.then(|| &a[six.clone()]),
                            &mut ms[j],
                            &mut ss[j],
                            &mut shared,
                            &mut ws,
                        );
                        let Some(stepped) = done else {
                            continue;
                        };
                        let (m, slot) = (&ms[j], &mut ss[j]);
                        if slot.error.is_some() {
                            failed.store(true, std::sync::atomic::Ordering::Relaxed);
                            continue;
                        }
                        m.write_row(
                            &mut q[six.clone()],
                            &mut qd[six.clone()],
                            &mut current[six.clone()],
                            &mut pose[six.clone()],
                            &mut twist[six],
                            &mut time[j],
                            &mut status[j],
                        );
                        let o = OBSERVATION_SIZE * j..OBSERVATION_SIZE * (j + 1);
                        let (r, te, tr) = observe(task, m, &slot.home_legs, &mut obs[o], stepped);
                        reward[j] = r;
                        term[j] = te;
                        trunc[j] = tr;
                        slot.done = te || tr;
                    }
                });
        });
        if !failed.load(std::sync::atomic::Ordering::Relaxed) {
            return Ok(());
        }
        match self
            .slots
            .iter_mut()
            .enumerate()
            .find_map(|(i, s)| s.error.take().map(|e| (i, e)))
        {
            Some((i, e)) => Err(Error::input(format!("episode of plant {i}"), e.to_string())),
            None => Ok(()),
        }
    }
}

/// What a member does in a task's call: a member whose episode ended at the last step
/// (stepping, `action` given) or that is marked for reset (resetting) starts its next
/// episode; with `action` (its row of the actions) the others step. Returns `None` when the
/// member takes no part in the call, otherwise what [`observe`] needs (`Some(None)` after a
/// reset); an episode that cannot be started is kept in the slot's `error`.
fn step_member(
    task: &Task,
    options: &RunOptions,
    action: Option<&[f64]>,
    m: &mut Member,
    slot: &mut Slot,
    shared: &mut SharedReference,
    ws: &mut Workspaces,
) -> Option<Option<(Vector6<f64>, bool)>> {
    let reset = if action.is_some() {
        slot.done
    } else {
        slot.reset
    };
    if reset {
        slot.reset = false;
        match start_episode(task, &slot.base, options, m, &mut slot.rng) {
            Ok(e) => slot.episode = Some(e),
            Err(e) => slot.error = Some(e),
        }
        return Some(None);
    }
    let a = Vector6::from_column_slice(action?).map(|x| x.clamp(-1.0, 1.0));
    let running = m.status() == Status::Running;
    // The member's model is its slot's nominal platform (set at every episode's start), so
    // the platform's address is a key for it.
    let key = std::sync::Arc::as_ptr(&slot.base) as usize;
    debug_assert!(*m.plant().model() == *slot.base);
    m.step_in(
        ws,
        &a.component_mul(&task.action_scale),
        Some((shared, key)),
    );
    Some(Some((a, running)))
}

/// Draws member `m`'s next episode, rebuilds its plant on the drawn platform and resets it at
/// the drawn start.
fn start_episode(
    task: &Task,
    base: &Platform,
    options: &RunOptions,
    m: &mut Member,
    rng: &mut ChaCha8Rng,
) -> Result<Episode> {
    let e = task.draw(base, rng)?;
    let r = &task.randomization;
    let mut platform = if r.spec.is_empty() {
        base.clone()
    } else {
        base.perturbed(e.seed, &r.spec)?
    };
    if e.payload_mass > 0.0 {
        platform = platform.with_payload(e.payload_mass, &Vector3::zeros(), &Matrix3::zeros())?;
    }
    let mut opts = options.clone();
    opts.sensors.seed = e.seed;
    opts.command_delay = e.command_delay;
    let mut plant = Plant::new(platform, opts)?;
    plant.set_model(Some(base.clone()))?;
    m.set_plant(plant)?;
    m.set_trajectory(e.trajectory.clone())?;
    m.reset(&e.start, &Vector6::zeros());
    Ok(e)
}

/// Writes member `m`'s observation into `obs` and returns its reward, terminated and
/// truncated; `stepped` is the clipped action and whether the member ran before the step
/// (`None` on a reset).
fn observe(
    task: &Task,
    m: &Member,
    home_legs: &Vector6<f64>,
    obs: &mut [f64],
    stepped: Option<(Vector6<f64>, bool)>,
) -> (f64, bool, bool) {
    let meas = m.measurement();
    let reference = m.reference();
    let e = meas.q - reference.q;
    let ed = meas.qd - reference.qd;
    obs[0..6].copy_from_slice(e.as_slice());
    obs[6..12].copy_from_slice(ed.as_slice());
    obs[12..18].copy_from_slice((reference.q - home_legs).as_slice());
    obs[18..24].copy_from_slice(reference.qd.as_slice());
    let terminated = m.status() != Status::Running;
    let Some((a, was_running)) = stepped else {
        return (0.0, terminated, false);
    };
    if terminated {
        return (
            if was_running {
                -task.reward.penalty
            } else {
                0.0
            },
            true,
            false,
        );
    }
    let w = &task.reward;
    let r = -(e.norm_squared() / (w.position_scale * w.position_scale)
        + w.velocity_weight * ed.norm_squared() / (w.velocity_scale * w.velocity_scale)
        + w.action_weight * a.norm_squared())
        / 6.0;
    let truncated = m.plant().tick() >= task.horizon;
    (r, false, truncated)
}
