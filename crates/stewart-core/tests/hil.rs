//! The HIL server against a client in the same test: lockstep reproduces `simulate` bit for
//! bit; malformed datagrams and a second client are counted and refused; port reuse fails.

use std::net::UdpSocket;
use std::time::Duration;

use nalgebra::Vector6;
use stewart_core::hil::protocol::{self, status, Command, Hello, Packet};
use stewart_core::hil::{HilError, Mode, SafeAction, Server, ServerConfig};
use stewart_core::*;

fn pdplus() -> PdPlus {
    PdPlus::new(Vector6::repeat(4000.0), Vector6::repeat(150.0), None).unwrap()
}

fn client(addr: std::net::SocketAddr) -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    s.connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
    s
}

fn recv(s: &UdpSocket) -> Packet {
    let mut b = [0u8; 2048];
    let n = s.recv(&mut b).expect("an answer within 2 s");
    protocol::decode(&b[..n]).expect("a valid packet")
}

fn send(s: &UdpSocket, p: &Packet) {
    let mut b = [0u8; protocol::size::MAX];
    let n = protocol::encode(p, &mut b);
    s.send(&b[..n]).unwrap();
}

#[test]
fn lockstep_session_is_bit_identical_to_simulate_and_survives_bad_input() {
    let p = Platform::default().with_ideal_actuators();
    let traj = Trajectory::case2_printed(&p.home_pose);
    let ticks = 300u64;
    let options = RunOptions {
        duration: ticks as f64 * 1e-3,
        ..RunOptions::default()
    };
    let reference = simulate(&p, &traj, &mut pdplus(), &options, &mut |_| false, 0).unwrap();

    let plant = Plant::new(p.clone(), RunOptions::default()).unwrap();
    let config = ServerConfig {
        mode: Mode::Lockstep,
        ticks: Some(ticks),
        reference: Some(traj.clone()),
        idle_timeout: Some(Duration::from_secs(5)),
        command_limit: Some(1e4),
        ..ServerConfig::default()
    };
    let server = Server::bind(plant, config).unwrap();
    let addr = server.local_addr();
    // A second server on the same port fails clearly.
    let again = ServerConfig {
        bind: addr,
        ..ServerConfig::default()
    };
    match Server::bind(Plant::new(p.clone(), RunOptions::default()).unwrap(), again) {
        Err(HilError::Bind { in_use, .. }) => assert!(in_use),
        other => panic!(
            "expected a bind error, got {:?}",
            other.map(|s| s.local_addr())
        ),
    }
    let handle = server.spawn().unwrap();
    let c = client(addr);
    let start = traj.sample(0.0).to_task();
    send(
        &c,
        &Packet::Hello(Hello {
            pose: Some(start.pose.to_vector()),
            twist: Some(start.twist),
        }),
    );
    assert!(matches!(recv(&c), Packet::Welcome(_)));
    // Garbage of every kind, then a second client's hello.
    let mut bad = [0u8; protocol::size::MAX];
    let n = protocol::encode(
        &Packet::Command(Command {
            seq: 0,
            kind: CommandKind::Force,
            values: Vector6::repeat(1.0),
        }),
        &mut bad,
    );
    c.send(&bad[..n - 8]).unwrap(); // size
    c.send(b"hello there, plant").unwrap(); // magic
    let mut nan = bad;
    nan[24..32].copy_from_slice(&f64::NAN.to_le_bytes());
    c.send(&nan[..n]).unwrap(); // non-finite
    let mut big = bad;
    big[24..32].copy_from_slice(&2e4f64.to_le_bytes());
    c.send(&big[..n]).unwrap(); // beyond the limit
    let other = client(addr);
    send(&other, &Packet::Hello(Hello::default()));
    assert_eq!(recv(&other), Packet::Refuse(protocol::reason::BUSY));

    let mut law = pdplus();
    let mut forces = Vec::new();
    loop {
        let m = match recv(&c) {
            Packet::Measurement(m) => m,
            Packet::Bye => break,
            other => panic!("unexpected {other:?}"),
        };
        let meas = m.to_measurement();
        let r = p.joint_reference(&traj.sample(meas.time)).unwrap();
        let (u, _) = control_step(&p, &mut law, &meas, &r).unwrap();
        forces.push(u);
        send(
            &c,
            &Packet::Command(Command {
                seq: m.seq,
                kind: CommandKind::Force,
                values: u,
            }),
        );
        if m.status == status::FINAL {
            assert!(matches!(recv(&c), Packet::Bye));
            break;
        }
    }
    let s = handle.stop();
    assert_eq!(s.stats.status, "completed");
    assert_eq!(s.record.time.len(), ticks as usize + 1);
    assert_eq!(s.record.q, reference.q);
    assert_eq!(s.record.pose, reference.pose);
    assert_eq!(s.record.force, reference.force);
    assert_eq!(s.record.q_desired, reference.q_desired);
    assert_eq!(forces, reference.force);
    let m = &s.stats.malformed;
    assert_eq!((m.total, m.size, m.magic, m.non_finite), (3, 1, 1, 1));
    assert_eq!(s.stats.commands.out_of_limits, 1);
    assert_eq!(s.stats.refused, 1);
    assert_eq!(s.stats.commands.accepted, ticks + 1);
}

#[test]
fn non_loopback_addresses_need_permission() {
    let plant = Plant::new(Platform::default(), RunOptions::default()).unwrap();
    let config = ServerConfig {
        bind: "0.0.0.0:0".parse().unwrap(),
        ..ServerConfig::default()
    };
    assert!(matches!(
        Server::bind(plant, config),
        Err(HilError::NotLoopback { .. })
    ));
}

#[test]
fn realtime_watchdog_holds_gravity_from_its_period_on_and_never_runs_early() {
    let p = Platform::default();
    let plant = Plant::new(p.clone(), RunOptions::default()).unwrap();
    let watchdog = 15u32;
    let config = ServerConfig {
        mode: Mode::Realtime,
        ticks: Some(200),
        watchdog_periods: watchdog,
        safe_action: SafeAction::Gravity,
        idle_timeout: Some(Duration::from_secs(5)),
        ..ServerConfig::default()
    };
    let server = Server::bind(plant, config).unwrap();
    let addr = server.local_addr();
    let handle = server.spawn().unwrap();
    let c = client(addr);
    send(&c, &Packet::Hello(Hello::default()));
    // A client that never commands: read until the bye (bounded by count and timeout).
    let mut flagged = Vec::new();
    for _ in 0..1000 {
        match recv(&c) {
            Packet::Measurement(m) => {
                flagged.push((m.seq, m.flags & protocol::flags::WATCHDOG != 0))
            }
            Packet::Bye => break,
            _ => {}
        }
    }
    let s = handle.stop();
    assert_eq!(s.stats.status, "completed");
    assert_eq!(s.stats.ticks, 200);
    let w = &s.hil.wall_time;
    for (k, t) in w.iter().enumerate() {
        assert!(
            *t >= k as f64 * 1e-3 - 1e-6,
            "measurement {k} left early at {t} s"
        );
    }
    // Periods 0..watchdog-2 hold the start's gravity command unflagged; the watchdog acts
    // at the `watchdog`-th silent period (row watchdog - 1) and stays.
    let first = s.hil.watchdog.iter().position(|&x| x).unwrap();
    assert_eq!(first, watchdog as usize - 1);
    assert!(s.hil.watchdog[first..].iter().all(|&x| x));
    assert_eq!(s.stats.watchdog.trips, 1);
    for (k, u) in s.hil.command.iter().enumerate() {
        let pose = Pose::from_vector(&s.record.pose[k]);
        let g = p.joint_dynamics(&pose).unwrap().gravity;
        assert!((u - g).abs().max() < 1e-9 * g.abs().max());
    }
    for (seq, flag) in flagged {
        if seq > 0 {
            assert_eq!(
                flag,
                s.hil.watchdog[seq as usize - 1],
                "flag of measurement {seq}"
            );
        }
    }
    eprintln!("{}", s.stats.summary());
}

#[test]
fn a_silent_client_ends_a_realtime_session_after_the_idle_timeout() {
    let plant = Plant::new(Platform::default(), RunOptions::default()).unwrap();
    let config = ServerConfig {
        mode: Mode::Realtime,
        idle_timeout: Some(Duration::from_millis(50)),
        ..ServerConfig::default()
    };
    let server = Server::bind(plant, config).unwrap();
    let handle = server.spawn().unwrap();
    let c = client(handle.local_addr());
    send(&c, &Packet::Hello(Hello::default()));
    let t0 = std::time::Instant::now();
    while !handle.is_finished() && t0.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(handle.is_finished(), "the session did not end within 5 s");
    let s = handle.stop();
    assert_eq!(s.stats.status, "interrupted");
    assert_eq!(s.stats.end_reason, "the client went silent");
    assert!(s.stats.ticks >= 40, "{} ticks", s.stats.ticks);
}
