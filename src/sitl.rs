//! `compound-sitl [sitl]`: the MAVLink vehicle. Resolves the links, the instance offsets, the
//! home origin and the state directory from the command line, builds the flight, loads the
//! parameters, the mission (`--mission FILE`, else the stored one) and the signing state (key
//! and policy from `--signing-*`, else the stored key), and runs the SITL loop until Ctrl-C or
//! SIGTERM.

use crate::cli::{PlantArgs, SitlArgs};
use anyhow::{Context, bail};
use autopilot::guidance::GuidanceLimits;
use compound_sitl::flight::{Flight, FlightSetup, PlantKind, Start};
use mission::endpoint::{EndpointSpec, Links, parse_udp};
use mission::flight::FlightSystem;
use mission::geo::{GeoOrigin, Geodetic};
use mission::params::{Params, names};
use mission::signing::{Key, LinkConfig, LinkPolicy, Signing};
use mission::tlog::Tlog;
use mission::vehicle::{COMPONENT_ID, Vehicle, VehicleConfig};
use sim::actuators::Actuators;
use sim::wind::WindConfig;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

/// Ports of instance 0: the ground station (MAVProxy's first `--out` in ArduPilot's
/// `sim_vehicle.py`), a second ground station or script (its second `--out`), the scripting
/// APIs (MAVSDK's default), and where the vehicle listens.
const GCS_PORT: u16 = 14550;
const GCS2_PORT: u16 = 14551;
const API_PORT: u16 = 14540;
const LISTEN_PORT: u16 = 14555;
/// Port offset per instance, as ArduPilot's SITL and `sim_vehicle.py` offset every port.
const INSTANCE_STRIDE: u16 = 10;
/// Largest instance number (its ports stay within 13550..=15545).
const MAX_INSTANCE: u16 = 99;

/// The default ports of instance `n`: every port moves by 10 per instance as in ArduPilot's
/// SITL; the ground-station ports and the listen port upward (14550, 14551, 14555 + 10·N), the
/// API port downward (14540 − 10·N), because 14540 + 10·N would be instance N − 1's
/// ground-station port. No two instances share a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InstancePorts {
    pub listen: u16,
    pub gcs: u16,
    pub gcs2: u16,
    pub api: u16,
}

impl InstancePorts {
    pub fn of(n: u16) -> Self {
        let offset = INSTANCE_STRIDE * n;
        Self {
            listen: LISTEN_PORT + offset,
            gcs: GCS_PORT + offset,
            gcs2: GCS2_PORT + offset,
            api: API_PORT - offset,
        }
    }

    /// The three ports sent to.
    pub fn outputs(&self) -> [u16; 3] {
        [self.gcs, self.gcs2, self.api]
    }
}

/// The system id: `--sysid`, else 1 + N with `--auto-sysid`, else `None` (the stored
/// SYSID_THISMAV, 1 at first), as `sim_vehicle.py` keeps system id 1 for every instance
/// unless told otherwise.
fn sysid_arg(args: &SitlArgs) -> Option<u8> {
    match args.sysid {
        Some(id) => Some(id),
        None if args.auto_sysid => u8::try_from(1 + args.instance).ok(),
        None => None,
    }
}

/// The default `--home`: ArduPilot SITL's default location, CMAC (Canberra Model Aircraft
/// Club, Australia), ground altitude 584 m above sea level, heading 353°, so that missions
/// and scripts written for ArduPilot's SITL fly here unchanged.
pub const DEFAULT_HOME: &str = "-35.363261,149.165230,584,353";

/// The home of the run: latitude, longitude (deg), altitude above sea level (m) and the
/// initial heading (deg).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomeArg {
    pub position: Geodetic,
    pub heading_deg: f64,
}

/// Parses `LAT,LON,ALT,HDG`.
pub fn parse_home(text: &str) -> anyhow::Result<HomeArg> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 4 {
        bail!("--home {text:?}: expected LAT,LON,ALT,HDG (deg, deg, m, deg)");
    }
    let mut v = [0.0; 4];
    for (i, (p, name)) in parts.iter().zip(["LAT", "LON", "ALT", "HDG"]).enumerate() {
        v[i] = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .with_context(|| format!("--home {name} {p:?} is not a number"))?;
    }
    let ranges = [
        (-90.0, 90.0),
        (-180.0, 180.0),
        (-500.0, 9000.0),
        (-360.0, 360.0),
    ];
    for (i, ((lo, hi), name)) in ranges.iter().zip(["LAT", "LON", "ALT", "HDG"]).enumerate() {
        if !(*lo..=*hi).contains(&v[i]) {
            bail!("--home {name} = {} is outside {lo}..={hi}", v[i]);
        }
    }
    Ok(HomeArg {
        position: Geodetic {
            lat_deg: v[0],
            lon_deg: v[1],
            alt_m: v[2],
        },
        heading_deg: v[3],
    })
}

/// The per-user state directory of an instance: `$XDG_STATE_HOME/compound-sitl/instance-N`,
/// else `~/.local/state/compound-sitl/instance-N`.
fn default_state_dir(instance: u16) -> anyhow::Result<PathBuf> {
    let base = match std::env::var_os("XDG_STATE_HOME").filter(|v| !v.is_empty()) {
        Some(d) => PathBuf::from(d),
        None => {
            let home = std::env::var_os("HOME")
                .filter(|v| !v.is_empty())
                .context("no HOME or XDG_STATE_HOME: give --state-dir")?;
            PathBuf::from(home).join(".local").join("state")
        }
    };
    Ok(base
        .join("compound-sitl")
        .join(format!("instance-{instance}")))
}

fn loopback(port: u16) -> SocketAddr {
    ([127, 0, 0, 1], port).into()
}

/// The endpoints: the listen sockets (default: loopback on the instance's listen port), then
/// the outputs (always the instance's ground-station, second ground-station and API ports on
/// loopback, see [`InstancePorts`], plus every `--out`).
fn endpoints(args: &SitlArgs) -> anyhow::Result<Vec<EndpointSpec>> {
    let ports = InstancePorts::of(args.instance);
    let mut specs = Vec::new();
    if args.listen.is_empty() {
        specs.push(EndpointSpec::Listen(loopback(ports.listen)));
    }
    for l in &args.listen {
        specs.push(EndpointSpec::Listen(
            parse_udp(l).map_err(|e| anyhow::anyhow!("--listen {e}"))?,
        ));
    }
    for port in ports.outputs() {
        specs.push(EndpointSpec::Out(loopback(port)));
    }
    for o in &args.out {
        specs.push(EndpointSpec::Out(
            parse_udp(o).map_err(|e| anyhow::anyhow!("--out {e}"))?,
        ));
    }
    Ok(specs)
}

/// The signing state: the one stored in `state_dir` with the command line's key (if any) in
/// effect, and each endpoint's policy. `--signing-allow-unsigned` and `--signing-trusted` must
/// name endpoints of `specs`.
fn signing(
    args: &SitlArgs,
    specs: &[EndpointSpec],
    state_dir: &std::path::Path,
) -> anyhow::Result<Signing> {
    let mut links = vec![LinkConfig::default(); specs.len()];
    let mut mark = |option: &str, texts: &[String], set: fn(&mut LinkConfig)| {
        for text in texts {
            let addr = parse_udp(text).map_err(|e| anyhow::anyhow!("{option} {e}"))?;
            let mut found = false;
            for (link, spec) in links.iter_mut().zip(specs) {
                if matches!(*spec, EndpointSpec::Listen(a) | EndpointSpec::Out(a) if a == addr) {
                    set(link);
                    found = true;
                }
            }
            if !found {
                bail!("{option} {text}: not an endpoint (--listen, --out or a default one)");
            }
        }
        Ok(())
    };
    mark(
        "--signing-allow-unsigned",
        &args.signing_allow_unsigned,
        |l| l.policy = LinkPolicy::AllowUnsigned,
    )?;
    mark("--signing-trusted", &args.signing_trusted, |l| {
        l.trusted = true
    })?;
    let mut signing = Signing::load(state_dir, links).map_err(|e| {
        anyhow::anyhow!("the signing state {e} (fix it or delete it to start unsigned)")
    })?;
    let key = match (&args.signing_key, &args.signing_passphrase) {
        (Some(path), _) => Some(Key::read(path).map_err(|e| anyhow::anyhow!("--signing-key {e}"))?),
        (None, Some(text)) => Some(Key::from_passphrase(text)),
        (None, None) => None,
    };
    if let Some(key) = key {
        signing.override_key(key);
    }
    Ok(signing)
}

/// The flight: on the ground at the origin with the `--home` heading, calm air (the wind
/// comes from the SIM_WIND_* parameters), the aircraft's built-in gains or `--gains`.
/// Returns it with the aircraft's actuators (for the PWM mapping of SERVO_OUTPUT_RAW).
fn build_flight(plant: &PlantArgs, home: &HomeArg) -> anyhow::Result<(Flight, Actuators)> {
    let r = crate::plant_arg::resolve(plant, None, PlantKind::Nonlinear)?;
    let (aircraft, gains, lpv) = (r.aircraft, r.gains, r.lpv);
    let actuators = aircraft.actuators;
    let flight = Flight::new(FlightSetup {
        aircraft,
        lpv,
        nonlinear_steps: sim::nonlinear::Steps::OWN,
        gains,
        guidance: GuidanceLimits::default(),
        wind: WindConfig::default(),
        seed: 0,
        start: Start::OnGround {
            heading_rad: home.heading_deg.to_radians(),
        },
    })?;
    Ok((flight, actuators))
}

/// Runs the vehicle.
pub fn run(args: &SitlArgs) -> anyhow::Result<()> {
    if args.instance > MAX_INSTANCE {
        bail!("--instance {} is outside 0..={MAX_INSTANCE}", args.instance);
    }
    let home = parse_home(&args.home)?;
    let specs = endpoints(args)?;
    let state_dir = match &args.state_dir {
        Some(d) => d.clone(),
        None => default_state_dir(args.instance)?,
    };
    std::fs::create_dir_all(&state_dir)
        .with_context(|| format!("cannot create the state directory {}", state_dir.display()))?;
    let stale = mission::persist::remove_stale_temporaries(&state_dir)
        .with_context(|| format!("cleaning the state directory {}", state_dir.display()))?;
    if stale > 0 {
        eprintln!(
            "removed {stale} temporary file(s) of an interrupted write in {}",
            state_dir.display()
        );
    }

    let signing = signing(args, &specs, &state_dir)?;
    let (flight, flight_actuators) = build_flight(&args.plant, &home)?;
    let mut flight: Box<dyn FlightSystem> = Box::new(flight);
    let mut params = Params::new(flight.tunables(), Some(&state_dir));
    for warning in params.load(flight.as_mut()) {
        eprintln!("warning: {warning}");
    }
    if let Some(sysid) = sysid_arg(args) {
        params
            .set_transient(names::SYSID_THISMAV, f64::from(sysid), flight.as_mut())
            .map_err(|e| anyhow::anyhow!("--sysid: {e}"))?;
    }
    if let Some(speedup) = args.speedup {
        params
            .set_transient(names::SIM_SPEEDUP, speedup, flight.as_mut())
            .map_err(|e| anyhow::anyhow!("--speedup: {e}"))?;
    }
    let system_id = params.vehicle(names::SYSID_THISMAV) as u8;
    let start_unix_us = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64);
    let config = VehicleConfig {
        system_id,
        origin: GeoOrigin::new(home.position),
        actuators: flight_actuators,
        start_unix_us,
        state_dir: Some(state_dir.clone()),
    };
    let mut vehicle = Vehicle::new(config, params);
    // The mission: a --mission file (stored for the next start), else the stored one; either
    // refused when an item lies farther from home than MIS_MAX_DIST.
    let max_distance_m = vehicle.params().vehicle(names::MIS_MAX_DIST);
    let mission = match &args.mission {
        Some(path) => {
            let m = mission::mission_file::load(path)
                .with_context(|| format!("--mission {}", path.display()))?;
            m.check_distance(&home.position, max_distance_m)
                .map_err(|e| anyhow::anyhow!("--mission {}: {e}", path.display()))?;
            Some(m)
        }
        None => mission::store::load(&state_dir)
            .with_context(|| format!("the stored mission in {}", state_dir.display()))?
            .filter(|m| match m.check_distance(&home.position, max_distance_m) {
                Ok(()) => true,
                Err(e) => {
                    eprintln!(
                        "warning: the stored mission in {} is not loaded: {e}",
                        state_dir.display()
                    );
                    false
                }
            }),
    };
    if let Some(m) = mission {
        vehicle.set_mission(m).map_err(|e| anyhow::anyhow!(e))?;
    }
    let tlog = if args.no_tlog {
        None
    } else {
        let path = args
            .tlog
            .clone()
            .unwrap_or_else(|| state_dir.join("flight.tlog"));
        Some(Tlog::create(&path).with_context(|| format!("cannot create {}", path.display()))?)
    };

    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    let summary = runtime.block_on(async {
        let mut links = Links::open(&specs, system_id, COMPONENT_ID, tlog)
            .await?
            .with_signing(signing);
        let addrs: Vec<String> = links.local_addrs().iter().map(|a| a.to_string()).collect();
        eprintln!(
            "compound-sitl: system {system_id}, sockets {}, sending to {}, state in {}, signing {}",
            addrs.join(" "),
            specs
                .iter()
                .filter_map(|s| match s {
                    EndpointSpec::Out(a) => Some(a.to_string()),
                    EndpointSpec::Listen(_) => None,
                })
                .collect::<Vec<_>>()
                .join(" "),
            state_dir.display(),
            if links.signing_on() { "on" } else { "off" }
        );
        mission::sitl::run(
            flight.as_mut() as &mut dyn FlightSystem,
            &mut vehicle,
            &mut links,
            mission::sitl::shutdown_signal(),
        )
        .await
    })?;
    eprintln!(
        "compound-sitl: stopped at t = {:.1} s after {} steps in {:.1} s ({} frames in, {} out, \
         {} datagrams dropped on a full inbound queue)",
        summary.sim_time_s,
        summary.steps,
        summary.wall_time_s,
        summary.links.frames_in,
        summary.links.frames_out,
        summary.links.inbound_dropped
    );
    let s = summary.links.signing;
    if s != mission::signing::SigningCounters::default() {
        eprintln!(
            "compound-sitl: signing: {} signed accepted, {} unsigned allowed, {} unsigned \
             dropped, {} bad signature dropped, {} replayed dropped, SETUP_SIGNING {} applied \
             {} refused",
            s.accepted_signed,
            s.unsigned_allowed,
            s.unsigned_dropped,
            s.bad_signature_dropped,
            s.replayed_dropped,
            s.setup_accepted,
            s.setup_refused
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_is_parsed_and_checked() {
        let h = parse_home("43.4356, 5.2148, 20, 90").unwrap();
        assert_eq!(h.position.lat_deg, 43.4356);
        assert_eq!(h.heading_deg, 90.0);
        let e = parse_home("95,5,20,0").unwrap_err().to_string();
        assert!(e.contains("LAT") && e.contains("-90..=90"), "{e}");
        assert!(parse_home("1,2,3").is_err());
        assert!(
            parse_home("1,x,3,4")
                .unwrap_err()
                .to_string()
                .contains("LON")
        );
    }

    #[test]
    fn the_default_home_is_cmac() {
        let h = parse_home(DEFAULT_HOME).unwrap();
        assert_eq!(h.position.lat_deg, -35.363261);
        assert_eq!(h.position.lon_deg, 149.165230);
        assert_eq!(h.position.alt_m, 584.0);
        assert_eq!(h.heading_deg, 353.0);
        use clap::Parser;
        let a = crate::cli::Cli::parse_from(["compound-sitl"]).sitl;
        assert_eq!(a.home, DEFAULT_HOME);
    }

    /// The ports each instance binds or sends to by default, from its endpoints.
    fn default_ports(instance: u16) -> Vec<u16> {
        use clap::Parser;
        let n = instance.to_string();
        let a = crate::cli::Cli::parse_from(["compound-sitl", "-I", n.as_str()]).sitl;
        endpoints(&a)
            .unwrap()
            .iter()
            .map(|s| match s {
                EndpointSpec::Listen(a) | EndpointSpec::Out(a) => a.port(),
            })
            .collect()
    }

    #[test]
    fn instances_share_no_port() {
        // Instance 0 keeps the ports clients expect: 14550/14551 (ArduPilot's sim_vehicle.py
        // outputs), 14540 (MAVSDK's default), listening on 14555.
        assert_eq!(default_ports(0), vec![14555, 14550, 14551, 14540]);
        // ArduPilot's rule: 10 per instance on every port.
        assert_eq!(default_ports(1), vec![14565, 14560, 14561, 14530]);
        assert_eq!(default_ports(3), vec![14585, 14580, 14581, 14510]);
        for i in 0..=3 {
            for j in 0..i {
                let (a, b) = (default_ports(i), default_ports(j));
                assert!(
                    a.iter().all(|p| !b.contains(p)),
                    "instances {i} {a:?} and {j} {b:?} share a port"
                );
            }
        }
        // And over every allowed instance: 4 distinct ports each, none shared.
        let mut all: Vec<u16> = (0..=MAX_INSTANCE)
            .flat_map(|n| {
                let p = InstancePorts::of(n);
                [p.listen, p.gcs, p.gcs2, p.api]
            })
            .collect();
        let count = all.len();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), count);
        assert_eq!(count, 4 * (usize::from(MAX_INSTANCE) + 1));
    }

    #[test]
    fn an_instance_keeps_system_id_1_unless_told() {
        use clap::Parser;
        let args = |argv: &[&str]| {
            let mut v = vec!["compound-sitl"];
            v.extend_from_slice(argv);
            crate::cli::Cli::parse_from(v).sitl
        };
        assert_eq!(sysid_arg(&args(&["-I", "3"])), None);
        assert_eq!(sysid_arg(&args(&["-I", "3", "--auto-sysid"])), Some(4));
        assert_eq!(sysid_arg(&args(&["--auto-sysid"])), Some(1));
        assert_eq!(sysid_arg(&args(&["-I", "3", "--sysid", "7"])), Some(7));
        let both = ["compound-sitl", "--sysid", "7", "--auto-sysid"];
        assert!(crate::cli::Cli::try_parse_from(both).is_err());
        assert!(crate::cli::Cli::try_parse_from(["compound-sitl", "--sysid", "0"]).is_err());
    }

    #[test]
    fn signing_options_name_endpoints() {
        use clap::Parser;
        let dir = std::env::temp_dir().join(format!("sitl-signing-{}", std::process::id()));
        let args = |extra: &[&str]| {
            let mut argv = vec!["compound-sitl", "--listen", "udp:127.0.0.1:5000"];
            argv.extend_from_slice(extra);
            crate::cli::Cli::parse_from(argv).sitl
        };
        let a = args(&[
            "--signing-passphrase",
            "x",
            "--signing-allow-unsigned",
            "udp:127.0.0.1:14540",
            "--signing-trusted",
            "udp:127.0.0.1:5000",
        ]);
        let specs = endpoints(&a).unwrap();
        let s = signing(&a, &specs, &dir).unwrap();
        assert!(s.is_on());
        // endpoints: the listen socket, 14550, 14551, 14540
        assert!(s.link(0).trusted && s.requires_signature(0));
        assert!(s.requires_signature(1) && !s.link(1).trusted);
        assert!(s.requires_signature(2));
        assert_eq!(s.link(3).policy, LinkPolicy::AllowUnsigned);
        assert!(!s.requires_signature(3));
        let a = args(&["--signing-allow-unsigned", "udp:127.0.0.1:14541"]);
        let e = signing(&a, &endpoints(&a).unwrap(), &dir).unwrap_err();
        assert!(e.to_string().contains("not an endpoint"), "{e}");
        let a = args(&[]);
        assert!(!signing(&a, &endpoints(&a).unwrap(), &dir).unwrap().is_on());
    }
}
