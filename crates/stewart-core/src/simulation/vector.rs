//! Many plants in lockstep: [`PlantVector`] holds N [`Plant`]s, each with its own platform,
//! options (sensors and their seed, disturbance, actuators, delays), an optional control law
//! and its reference trajectory, and steps them all in one call on a rayon pool
//! (docs/learning.md).
//!
//! A member's step is exactly what a lone plant does with the same inputs: the law's command
//! on the plant's model at the last measurement ([`Plant::control`]) plus the outside command,
//! then [`Plant::step`]. Members share nothing, so the results do not depend on the number of
//! threads, and an event stops only the member it happens in (its [`Status`] says which).
//! Outputs go into caller-owned buffers (`[f64]` of `6 N`, row-major `(N, 6)`), written in
//! place.

use nalgebra::Vector6;
use rayon::prelude::*;

use crate::control::controller::Controller;
use crate::control::step::Measurement;
use crate::control::trajectory::{JointReference, Trajectory};
use crate::error::{Error, Event, Result};
use crate::model::kinematics::Pose;
use crate::model::platform::Platform;
use crate::simulation::plant::{Plant, Workspaces};

/// What a member of a vector is doing, as a small code (the NumPy `status` array's `uint8`).
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Stepping.
    Running = 0,
    /// A leg left its stroke (no end stops).
    StrokeExceeded = 1,
    /// The pose came too near a singularity (`κ > κ_max`).
    Singular = 2,
    /// The state became non-finite.
    NonFinite = 3,
    /// Forward kinematics of the measured legs (pose estimation) failed.
    EstimateFailed = 4,
    /// The controller's model could not be built at the measured pose.
    ModelFailed = 5,
    /// The law's command or the reference was not finite.
    NonFiniteSignal = 6,
    /// The last reset asked for a pose outside the workspace (a leg out of its stroke, or
    /// singular): the member stays stopped until a reset that it can take.
    Unreachable = 7,
}

impl Status {
    /// Every status, by code.
    pub const ALL: [Status; 8] = [
        Status::Running,
        Status::StrokeExceeded,
        Status::Singular,
        Status::NonFinite,
        Status::EstimateFailed,
        Status::ModelFailed,
        Status::NonFiniteSignal,
        Status::Unreachable,
    ];

    /// The status an event that stopped a member stands for.
    pub fn of_event(event: &Event) -> Status {
        match event {
            Event::StrokeExceeded { .. } => Status::StrokeExceeded,
            Event::Singular { .. } => Status::Singular,
            Event::NonFinite { .. } => Status::NonFinite,
            Event::EstimateFailed { .. } => Status::EstimateFailed,
            Event::ModelFailed { .. } => Status::ModelFailed,
            Event::NonFiniteSignal { .. } => Status::NonFiniteSignal,
            // A contact is recorded, it does not stop; an error that names one is the model's.
            Event::EndStopContact { .. } => Status::ModelFailed,
        }
    }

    /// A short, stable name: `running`, the [`Event::kind`] of the event, or `unreachable`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::StrokeExceeded => "stroke_exceeded",
            Status::Singular => "singular",
            Status::NonFinite => "non_finite",
            Status::EstimateFailed => "estimate_failed",
            Status::ModelFailed => "model_failed",
            Status::NonFiniteSignal => "non_finite_signal",
            Status::Unreachable => "unreachable",
        }
    }
}

/// A member's control law: any [`Controller`] that threads may also share (every law of the
/// core is plain data).
pub type Law = Box<dyn Controller + Sync>;

/// One plant of a vector, with its optional control law and the reference the law tracks.
#[derive(Debug)]
pub struct Member {
    plant: Plant,
    law: Option<Law>,
    trajectory: Trajectory,
    reference: JointReference,
    measurement: Measurement,
    status: Status,
    /// Why the member stopped (an [`Error::Simulation`] with the time and event, or the reset's
    /// refusal), `None` while it runs.
    stop: Option<Error>,
}

impl Member {
    /// A member from a plant (in the state it is in), an optional law (its command is added to
    /// the outside command: a residual), and the law's reference (also what the tasks of
    /// [`crate::simulation::learning`] measure errors against). The law is told of the run
    /// ([`Controller::begin_run`]) and reset.
    pub fn new(plant: Plant, law: Option<Law>, trajectory: Trajectory) -> Result<Self> {
        let mut plant = plant;
        let measurement = plant.measure()?;
        let reference = plant
            .model()
            .joint_reference(&trajectory.sample(plant.time()))?;
        let mut member = Member {
            plant,
            law,
            trajectory,
            reference,
            measurement,
            status: Status::Running,
            stop: None,
        };
        member.begin_law();
        Ok(member)
    }

    fn begin_law(&mut self) {
        if let Some(law) = self.law.as_deref_mut() {
            law.begin_run(Some(self.plant.platform()), self.plant.control_period());
            law.reset();
        }
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    /// The reference trajectory.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
    /// The joint reference at the present tick (on the controller's model).
    pub fn reference(&self) -> &JointReference {
        &self.reference
    }
    /// The last measurement.
    pub fn measurement(&self) -> &Measurement {
        &self.measurement
    }
    /// Running, or why it stopped.
    pub fn status(&self) -> Status {
        self.status
    }
    /// The error that stopped the member (time and event), if it stopped.
    pub fn stop(&self) -> Option<&Error> {
        self.stop.as_ref()
    }

    /// Puts the member's plant at `pose` with `twist` at time 0 and resets its law. A pose the
    /// plant refuses leaves the member stopped with [`Status::Unreachable`] (or
    /// [`Status::ModelFailed`] when the reference cannot be built there).
    pub fn reset(&mut self, pose: &Vector6<f64>, twist: &Vector6<f64>) {
        match self.plant.reset(&Pose::from_vector(pose), twist) {
            Ok(m) => {
                self.measurement = m;
                match self.refresh_reference() {
                    Ok(()) => {
                        self.status = Status::Running;
                        self.stop = None;
                        self.begin_law();
                    }
                    Err(e) => self.stopped(Status::ModelFailed, e),
                }
            }
            Err(e) => self.stopped(Status::Unreachable, e),
        }
    }

    /// Replaces the reference trajectory (from the present tick on).
    pub fn set_trajectory(&mut self, trajectory: Trajectory) -> Result<()> {
        let reference = self
            .plant
            .model()
            .joint_reference(&trajectory.sample(self.plant.time()))?;
        self.trajectory = trajectory;
        self.reference = reference;
        Ok(())
    }

    /// Replaces the plant (a new platform or options, e.g. a new draw of the randomization),
    /// in the state it is in.
    pub fn set_plant(&mut self, plant: Plant) -> Result<()> {
        self.plant = plant;
        self.measurement = self.plant.measure()?;
        self.refresh_reference()?;
        self.status = Status::Running;
        self.stop = None;
        self.begin_law();
        Ok(())
    }

    fn refresh_reference(&mut self) -> Result<()> {
        self.reference = self
            .plant
            .model()
            .joint_reference(&self.trajectory.sample(self.plant.time()))?;
        Ok(())
    }

    /// [`Member::refresh_reference`] through `shared`, the joint reference last computed on
    /// the same model (`model`: a key that stands for the value of the member's
    /// [`Plant::model`], as [`SharedReference::get`] requires), trajectory and time.
    fn refresh_reference_shared(
        &mut self,
        shared: Option<(&mut SharedReference, usize)>,
    ) -> Result<()> {
        match shared {
            None => self.refresh_reference(),
            Some((shared, model)) => {
                self.reference = shared.get(
                    model,
                    self.plant.model(),
                    &self.trajectory,
                    self.plant.time(),
                )?;
                Ok(())
            }
        }
    }

    fn stopped(&mut self, status: Status, e: Error) {
        self.status = status;
        self.stop = Some(e);
    }

    /// The command the member acts: the law's on the last measurement plus `outside`.
    pub fn command(&mut self, outside: &Vector6<f64>) -> Result<Vector6<f64>> {
        match self.law.as_deref_mut() {
            Some(law) => {
                let u = self
                    .plant
                    .control_command(law, &self.measurement, &self.reference)?;
                Ok(u + outside)
            }
            None => Ok(*outside),
        }
    }

    /// One control period under `outside` (the law's command added), unless the member is
    /// stopped; an event stops it.
    pub fn step(&mut self, outside: &Vector6<f64>) {
        self.step_shared(outside, None)
    }

    /// [`Member::step_shared`] with the workspaces `ws` lent to the plant for the step
    /// ([`Plant::lend`]: the same results, with memory the thread just used).
    pub(crate) fn step_in(
        &mut self,
        ws: &mut Workspaces,
        outside: &Vector6<f64>,
        shared: Option<(&mut SharedReference, usize)>,
    ) {
        if self.status != Status::Running {
            return;
        }
        self.plant.lend(ws);
        self.step_shared(outside, shared);
        self.plant.take_back(ws);
    }

    /// [`Member::step`], the new tick's joint reference taken through `shared` (see
    /// [`Member::refresh_reference_shared`]).
    pub(crate) fn step_shared(
        &mut self,
        outside: &Vector6<f64>,
        shared: Option<(&mut SharedReference, usize)>,
    ) {
        if self.status != Status::Running {
            return;
        }
        let t1 = self.plant.time() + self.plant.control_period();
        let out = match self.command(outside) {
            Ok(u) => self.plant.step(&u),
            Err(e @ Error::InvalidInput { .. }) => {
                // The law's command was not finite (check_command names the leg).
                let leg = match &e {
                    Error::InvalidInput { reason, .. } => leg_of(reason),
                    _ => None,
                };
                Err(Error::Simulation {
                    time: t1,
                    event: Event::NonFiniteSignal {
                        leg,
                        cause: Box::new(e),
                    },
                })
            }
            Err(e) => Err(e),
        }
        .and_then(|m| {
            self.measurement = m;
            self.refresh_reference_shared(shared)
        });
        if let Err(e) = out {
            let e = match e {
                e @ Error::Simulation { .. } => e,
                other => Error::Simulation {
                    time: t1,
                    event: Event::from_error(other),
                },
            };
            let status = match &e {
                Error::Simulation { event, .. } => Status::of_event(event),
                _ => Status::ModelFailed,
            };
            self.stopped(status, e);
        }
    }

    /// Writes the member's row: measured `q`, `q̇`, currents, the pose the controller uses,
    /// the true twist, the time and the status.
    fn write(&self, row: Row<'_>) {
        self.write_row(
            row.q,
            row.qd,
            row.current,
            row.pose,
            row.twist,
            row.time,
            row.status,
        );
    }

    /// [`Member::write`] into the seven pieces of a row.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn write_row(
        &self,
        q: &mut [f64],
        qd: &mut [f64],
        current: &mut [f64],
        pose: &mut [f64],
        twist: &mut [f64],
        time: &mut f64,
        status: &mut u8,
    ) {
        let m = &self.measurement;
        q.copy_from_slice(m.q.as_slice());
        qd.copy_from_slice(m.qd.as_slice());
        current.copy_from_slice(m.current.as_slice());
        pose.copy_from_slice(m.pose.to_vector().as_slice());
        twist.copy_from_slice(self.plant.state().twist.as_slice());
        *time = self.plant.time();
        *status = self.status as u8;
    }
}

/// The joint reference last computed, kept for the next member that asks for the same one:
/// members that track the same trajectory on the same model at the same tick (a task's
/// plants on one nominal platform, in step) compute it once. The reference is a function of
/// the model, the trajectory and the time only, so a member gets the bits it would compute.
#[derive(Debug, Default)]
pub(crate) struct SharedReference {
    /// The model's key, the time's bits, the trajectory and the reference.
    last: Option<(usize, u64, Trajectory, JointReference)>,
}

impl SharedReference {
    /// `model.joint_reference(&trajectory.sample(time))`, reused when the last call had the
    /// same `key`, trajectory and time. `key` must stand for the model's value: two calls with
    /// one key must pass equal models (a task keys its members by their shared nominal
    /// platform).
    pub(crate) fn get(
        &mut self,
        key: usize,
        model: &Platform,
        trajectory: &Trajectory,
        time: f64,
    ) -> Result<JointReference> {
        if let Some((k, t, tr, r)) = &self.last {
            if *k == key && *t == time.to_bits() && tr == trajectory {
                return Ok(*r);
            }
        }
        let r = model.joint_reference(&trajectory.sample(time))?;
        match &mut self.last {
            // The same trajectory at a new tick (the common case): no copy of it.
            Some((k, t, tr, last)) if tr == trajectory => {
                (*k, *t, *last) = (key, time.to_bits(), r);
            }
            last => *last = Some((key, time.to_bits(), trajectory.clone(), r)),
        }
        Ok(r)
    }
}

/// The leg named by `check_command`'s message ("... on leg 3 ...").
fn leg_of(reason: &str) -> Option<usize> {
    let rest = &reason[reason.find("on leg ")? + 7..];
    rest.split(|c: char| !c.is_ascii_digit())
        .next()?
        .parse()
        .ok()
}

/// The buffers a vector writes its members' outputs into: `(N, 6)` row-major for the
/// six-vectors, `(N,)` for the time and the status code.
#[derive(Debug)]
pub struct Outputs<'a> {
    /// Measured leg lengths (m).
    pub q: &'a mut [f64],
    /// Measured leg rates (m/s).
    pub qd: &'a mut [f64],
    /// Measured armature currents (A; zero with ideal actuators).
    pub current: &'a mut [f64],
    /// The pose the controller uses (true, or estimated), `[p; roll, pitch, yaw]` (m, rad).
    pub pose: &'a mut [f64],
    /// The true twist `[v; ω]` (m/s, rad/s).
    pub twist: &'a mut [f64],
    /// Time of each member's tick (s).
    pub time: &'a mut [f64],
    /// [`Status`] codes.
    pub status: &'a mut [u8],
}

/// One member's slice of the outputs.
struct Row<'a> {
    q: &'a mut [f64],
    qd: &'a mut [f64],
    current: &'a mut [f64],
    pose: &'a mut [f64],
    twist: &'a mut [f64],
    time: &'a mut f64,
    status: &'a mut u8,
}

impl Outputs<'_> {
    fn check(&self, n: usize) -> Result<()> {
        for (name, len, want) in [
            ("q", self.q.len(), 6 * n),
            ("qd", self.qd.len(), 6 * n),
            ("current", self.current.len(), 6 * n),
            ("pose", self.pose.len(), 6 * n),
            ("twist", self.twist.len(), 6 * n),
            ("time", self.time.len(), n),
            ("status", self.status.len(), n),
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

    fn row(&mut self, i: usize) -> Row<'_> {
        let s = 6 * i..6 * i + 6;
        Row {
            q: &mut self.q[s.clone()],
            qd: &mut self.qd[s.clone()],
            current: &mut self.current[s.clone()],
            pose: &mut self.pose[s.clone()],
            twist: &mut self.twist[s],
            time: &mut self.time[i],
            status: &mut self.status[i],
        }
    }
}

/// Refuses a non-finite entry of a `(k, 6)` buffer, naming the row (plant) and the leg.
pub(crate) fn check_rows(name: &str, values: &[f64], rows: &[usize]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(Error::input(
            name,
            format!(
                "plant {} has {} at entry {} (must be finite); nothing was stepped or reset",
                rows.get(k / 6).copied().unwrap_or(k / 6),
                values[k],
                k % 6
            ),
        )),
    }
}

/// The fewest members one piece of a parallel step takes: each piece lends its workspaces
/// ([`Plant::lend`]) and shares its joint references ([`SharedReference`]) across its
/// members.
pub(crate) const MIN_CHUNK: usize = 64;

/// N plants stepped in lockstep (see the module's documentation).
#[derive(Debug)]
pub struct PlantVector {
    members: Vec<Member>,
    pool: Option<rayon::ThreadPool>,
}

impl PlantVector {
    /// A vector of the members (at least one), stepped on rayon's global pool.
    pub fn new(members: Vec<Member>) -> Result<Self> {
        if members.is_empty() {
            return Err(Error::input("plants", "a vector needs at least one plant"));
        }
        Ok(PlantVector {
            members,
            pool: None,
        })
    }

    /// Steps on a pool of its own with `threads` threads (0: rayon's global pool).
    pub fn with_threads(mut self, threads: usize) -> Result<Self> {
        self.pool = match threads {
            0 => None,
            n => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .thread_name(|i| format!("stewart-vector-{i}"))
                    .build()
                    .map_err(|e| {
                        Error::input("threads", format!("cannot start the thread pool: {e}"))
                    })?,
            ),
        };
        Ok(self)
    }

    /// The threads a step runs on.
    pub fn threads(&self) -> usize {
        match &self.pool {
            Some(p) => p.current_num_threads(),
            None => rayon::current_num_threads(),
        }
    }

    /// Number of plants.
    pub fn len(&self) -> usize {
        self.members.len()
    }
    /// Never true (a vector has at least one plant).
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }
    /// The members.
    pub fn members(&self) -> &[Member] {
        &self.members
    }
    /// Member `i`, mutable (to replace its plant or its trajectory).
    pub fn member_mut(&mut self, i: usize) -> Result<&mut Member> {
        let n = self.members.len();
        self.members
            .get_mut(i)
            .ok_or_else(|| Error::input("index", format!("{i} is out of range for {n} plants")))
    }

    /// Refuses an index out of range, naming it.
    pub fn check_indices(&self, indices: &[usize]) -> Result<()> {
        let n = self.members.len();
        match indices.iter().find(|&&i| i >= n) {
            Some(i) => Err(Error::input(
                "indices",
                format!("{i} is out of range for {n} plants; nothing was reset"),
            )),
            None => Ok(()),
        }
    }

    /// Resets the members `indices` to `poses` (`6 k` entries, `None`: each platform's home)
    /// with `twists` (`None`: at rest), and writes their rows of `out`. Indices out of range or
    /// non-finite values are refused before anything is reset; a pose a member cannot take
    /// leaves that member [`Status::Unreachable`].
    pub fn reset(
        &mut self,
        indices: &[usize],
        poses: Option<&[f64]>,
        twists: Option<&[f64]>,
        out: &mut Outputs<'_>,
    ) -> Result<()> {
        out.check(self.len())?;
        self.check_indices(indices)?;
        for (name, v) in [("poses", poses), ("twists", twists)] {
            if let Some(v) = v {
                if v.len() != 6 * indices.len() {
                    return Err(Error::input(
                        name,
                        format!(
                            "has {} entries; {} indices need {}",
                            v.len(),
                            indices.len(),
                            6 * indices.len()
                        ),
                    ));
                }
                check_rows(name, v, indices)?;
            }
        }
        for (k, &i) in indices.iter().enumerate() {
            let m = &mut self.members[i];
            let pose = poses.map_or(m.plant.platform().home_pose, |p| {
                Vector6::from_column_slice(&p[6 * k..6 * k + 6])
            });
            let twist = twists.map_or_else(Vector6::zeros, |t| {
                Vector6::from_column_slice(&t[6 * k..6 * k + 6])
            });
            m.reset(&pose, &twist);
            m.write(out.row(i));
        }
        Ok(())
    }

    /// Writes every member's row of `out` (the state as it is).
    pub fn read(&self, out: &mut Outputs<'_>) -> Result<()> {
        out.check(self.len())?;
        for (i, m) in self.members.iter().enumerate() {
            m.write(out.row(i));
        }
        Ok(())
    }

    /// One control period of every running member under `commands` (`6 N` entries, added to
    /// each member's law), in parallel, writing every row of `out`. A non-finite command is
    /// refused (naming the plant and the entry) before anything is stepped.
    pub fn step(&mut self, commands: &[f64], out: &mut Outputs<'_>) -> Result<()> {
        let n = self.len();
        out.check(n)?;
        if commands.len() != 6 * n {
            return Err(Error::input(
                "commands",
                format!("has {} entries; {n} plants need {}", commands.len(), 6 * n),
            ));
        }
        check_rows("commands", commands, &[])?;
        self.for_each(commands, out, |ws, m, c, row| {
            m.step_in(ws, &Vector6::from_column_slice(c), None);
            m.write(row);
        });
        Ok(())
    }

    /// Runs `f` on every member with its command row and its output row, on the pool, with
    /// workspaces to lend ([`Plant::lend`]) for each piece of the work.
    fn for_each<F>(&mut self, commands: &[f64], out: &mut Outputs<'_>, f: F)
    where
        F: Fn(&mut Workspaces, &mut Member, &[f64], Row<'_>) + Sync,
    {
        let members = &mut self.members;
        let mut work = || {
            (
                members.par_iter_mut(),
                commands.par_chunks(6),
                out.q.par_chunks_mut(6),
                out.qd.par_chunks_mut(6),
                out.current.par_chunks_mut(6),
                out.pose.par_chunks_mut(6),
                out.twist.par_chunks_mut(6),
                out.time.par_iter_mut(),
                out.status.par_iter_mut(),
            )
                .into_par_iter()
                .with_min_len(MIN_CHUNK)
                .for_each_init(
                    Workspaces::new,
                    |ws, (m, c, q, qd, current, pose, twist, time, status)| {
                        f(
                            ws,
                            m,
                            c,
                            Row {
                                q,
                                qd,
                                current,
                                pose,
                                twist,
                                time,
                                status,
                            },
                        )
                    },
                )
        };
        match &self.pool {
            Some(pool) => pool.install(work),
            None => work(),
        }
    }

    /// Runs `f` on the members inside the vector's pool (the tasks' parallel steps).
    pub(crate) fn with_pool<F>(&mut self, f: F)
    where
        F: FnOnce(&mut [Member]) + Send,
    {
        let members = &mut self.members[..];
        match &self.pool {
            Some(pool) => pool.install(|| f(members)),
            None => f(members),
        }
    }

    /// The members' rows of `out` (as [`PlantVector::read`]) for the members `indices`.
    pub fn read_rows(&self, indices: &[usize], out: &mut Outputs<'_>) -> Result<()> {
        out.check(self.len())?;
        self.check_indices(indices)?;
        for &i in indices {
            self.members[i].write(out.row(i));
        }
        Ok(())
    }
}

/// Owned output buffers for one vector (what the tests and the benchmarks step into).
#[derive(Debug, Clone, PartialEq)]
pub struct Buffers {
    /// See [`Outputs`].
    pub q: Vec<f64>,
    /// See [`Outputs`].
    pub qd: Vec<f64>,
    /// See [`Outputs`].
    pub current: Vec<f64>,
    /// See [`Outputs`].
    pub pose: Vec<f64>,
    /// See [`Outputs`].
    pub twist: Vec<f64>,
    /// See [`Outputs`].
    pub time: Vec<f64>,
    /// See [`Outputs`].
    pub status: Vec<u8>,
}

impl Buffers {
    /// Buffers for `n` plants, zeroed.
    pub fn new(n: usize) -> Self {
        Buffers {
            q: vec![0.0; 6 * n],
            qd: vec![0.0; 6 * n],
            current: vec![0.0; 6 * n],
            pose: vec![0.0; 6 * n],
            twist: vec![0.0; 6 * n],
            time: vec![0.0; n],
            status: vec![0; n],
        }
    }

    /// The buffers as [`Outputs`].
    pub fn outputs(&mut self) -> Outputs<'_> {
        Outputs {
            q: &mut self.q,
            qd: &mut self.qd,
            current: &mut self.current,
            pose: &mut self.pose,
            twist: &mut self.twist,
            time: &mut self.time,
            status: &mut self.status,
        }
    }
}
