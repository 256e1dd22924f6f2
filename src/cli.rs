//! The command-line grammar (clap derive). Values here are raw user input; each subcommand
//! validates them before use.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "compound-sitl",
    version,
    about = "Software-in-the-loop flight simulator of a compound helicopter",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// With no subcommand: the MAVLink vehicle (`sitl`).
    #[command(flatten)]
    pub sitl: SitlArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Forces, moments, rotor power and torque, propeller thrusts and the wing/rotor lift share
    /// for a frozen flight condition (rotor flap and inflow converged to their periodic state).
    Loads(LoadsArgs),
    /// Trim one flight condition or sweep over speed (table, JSON, CSV with --out).
    Trim(TrimArgs),
    /// The point models (A, B with names and units) at a trimmed condition or over the grid.
    Linearize(LinearizeArgs),
    /// Named modes (eigen-analysis of the point models) over a speed sweep, with plots.
    Modes(ModesArgs),
    /// The LPV model of the paper's section 4: build its tables, check them against the
    /// nonlinear plant.
    #[command(subcommand)]
    Lpv(LpvCommand),
    /// Performance figures of the simulator.
    Bench(BenchArgs),
    /// Design the SCAS gains (LQR per grid node of the LPV model); write the gains TOML.
    DesignGains(DesignGainsArgs),
    /// The SCAS: closed-loop checks of its gains.
    #[command(subcommand)]
    Scas(ScasCommand),
    /// Fly a scenario (file or built-in name, e.g. `envelope`) headless; CSV, summary JSON and
    /// Fig. 6 plots; exit 1 when it fails.
    Scenario(ScenarioArgs),
    /// Fly many scenarios and turbulence seeds in parallel; one JSON line per run.
    Batch(BatchArgs),
    /// The built-in Lynx and Bo105 against published derivatives, eigenvalues and trims (table,
    /// CSV, JSON and figures with --out); exit 1 when a quantity is beyond its tolerance.
    Validate(ValidateArgs),
    /// The MAVLink vehicle (the default): flies the aircraft for ground stations and scripts
    /// over UDP until Ctrl-C.
    Sitl(SitlArgs),
}

/// Aircraft, plant and gains of a flight.
#[derive(Debug, Args)]
pub struct PlantArgs {
    /// Built-in aircraft name or aircraft file; default: a scenario's, else the built-in
    /// default.
    #[arg(long)]
    pub aircraft: Option<String>,
    /// Plant to fly; default: a scenario's, else the nonlinear plant.
    #[arg(long, value_enum)]
    pub plant: Option<compound_sitl::flight::PlantKind>,
    /// LPV model file (from `lpv build`) for the LPV plant; default: built on the default grid.
    #[arg(long)]
    pub lpv: Option<PathBuf>,
    /// Gains file (from `design-gains`); default: the aircraft's built-in gains.
    #[arg(long)]
    pub gains: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ScenarioArgs {
    /// Scenario file (TOML) or built-in name (`envelope`).
    pub scenario: String,
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Turbulence seed; default: the scenario's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Directory for the CSV, the summary JSON and the figures.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Fly on both plants and print the RMS differences of the LPV run from the nonlinear one.
    #[arg(long, conflicts_with = "plant")]
    pub compare_plants: bool,
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BatchArgs {
    #[command(subcommand)]
    pub command: Option<BatchCommand>,
    /// Scenario files or built-in names.
    #[arg(required = true)]
    pub scenarios: Vec<String>,
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Turbulence seeds per scenario (the scenario's seed, +1, …).
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Run only shard I of N (`I/N`, 0-based): runs whose index is I modulo N.
    #[arg(long)]
    pub shard: Option<String>,
    /// Parallel runs; default: the available cores.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// JSON-lines output file; default: standard output.
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum BatchCommand {
    /// Merge the JSON lines of a campaign's shards (`batch --shard I/N -o FILE`) into the
    /// unsharded campaign's lines, in run order; refuses a run given twice or missing.
    Merge(BatchMergeArgs),
}

#[derive(Debug, Args)]
pub struct BatchMergeArgs {
    /// The shards' JSON-lines files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Output file; default: standard output.
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SitlArgs {
    /// Aircraft (default: the built-in x3), plant (default: nonlinear), LPV model and gains.
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Simulation speed over wall time (also the SIM_SPEEDUP parameter); default: the stored
    /// parameter (1 at first).
    #[arg(long)]
    pub speedup: Option<f64>,
    /// Also send to this endpoint, `udp:HOST:PORT` (repeatable); 127.0.0.1:14550 and :14551
    /// (+10·instance) and 127.0.0.1:14540 (−10·instance) are always sent to.
    #[arg(long, value_name = "udp:HOST:PORT")]
    pub out: Vec<String>,
    /// Listen on this endpoint, `udp:HOST:PORT` (repeatable); default udp:127.0.0.1:14555
    /// (+10·instance).
    #[arg(long, value_name = "udp:HOST:PORT")]
    pub listen: Vec<String>,
    /// Instance number: every default port 10·N away (see --out, --listen), its own default
    /// state directory; the system id stays 1 (see --sysid, --auto-sysid).
    #[arg(short = 'I', long, default_value_t = 0)]
    pub instance: u16,
    /// Home and NED origin: LAT,LON,ALT,HDG (deg, deg, m above sea level of the ground,
    /// deg); default ArduPilot's SITL location, CMAC (Canberra Model Aircraft Club).
    #[arg(
        long,
        default_value = crate::sitl::DEFAULT_HOME,
        allow_hyphen_values = true
    )]
    pub home: String,
    /// Where parameters, the mission and the tlog are kept; default
    /// $XDG_STATE_HOME/compound-sitl/instance-N (or ~/.local/state/...).
    #[arg(long)]
    pub state_dir: Option<PathBuf>,
    /// Mission to store and fly in AUTO: a QGC WPL 110 file or a QGroundControl `.plan`;
    /// default: the mission stored in the state directory.
    #[arg(long)]
    pub mission: Option<PathBuf>,
    /// System id (default: the stored SYSID_THISMAV, else 1), for this run only.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=250))]
    pub sysid: Option<u8>,
    /// System id 1 + instance (as `sim_vehicle.py --auto-sysid`), for this run only.
    #[arg(long, conflicts_with = "sysid")]
    pub auto_sysid: bool,
    /// The .tlog of every frame in and out; default flight.tlog in the state directory.
    #[arg(long)]
    pub tlog: Option<PathBuf>,
    /// Write no .tlog.
    #[arg(long)]
    pub no_tlog: bool,
    /// MAVLink 2 signing key file: 32 raw bytes or 64 hexadecimal digits. Every link then
    /// signs what it sends and drops unsigned, forged and replayed frames (see
    /// --signing-allow-unsigned); used instead of the key stored in the state directory,
    /// without replacing it there.
    #[arg(long, value_name = "FILE", conflicts_with = "signing_passphrase")]
    pub signing_key: Option<PathBuf>,
    /// MAVLink 2 signing key as a passphrase: the key is its SHA-256, as MAVProxy's `signing
    /// setup PASSPHRASE` derives it. As --signing-key otherwise.
    #[arg(long, value_name = "TEXT")]
    pub signing_passphrase: Option<String>,
    /// With a signing key: this endpoint (a --listen or --out one, or a default one such as
    /// udp:127.0.0.1:14540) also accepts unsigned frames, e.g. for MAVSDK, which cannot sign;
    /// they never change the key. Repeatable.
    #[arg(long, value_name = "udp:HOST:PORT")]
    pub signing_allow_unsigned: Vec<String>,
    /// While no signing key is set, accept SETUP_SIGNING (the first key) in unsigned frames on
    /// this endpoint, e.g. a local MAVProxy's `signing setup`. Once a key is set only frames
    /// signed with it may change it. Repeatable.
    #[arg(long, value_name = "udp:HOST:PORT")]
    pub signing_trusted: Vec<String>,
}

#[derive(Debug, Subcommand)]
pub enum LpvCommand {
    /// Trim and linearise over the scheduling grid; write the LPV model as JSON.
    Build(LpvBuildArgs),
    /// Compare the LPV model with the nonlinear plant on and off the grid (exit 1 on failure).
    Check(LpvCheckArgs),
}

#[derive(Debug, Args)]
pub struct LpvBuildArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// Grid file (`airspeed_m_s = [...]`, `rotor_speed_rpm = [...]`); default: the aircraft's
    /// default grid.
    #[arg(long)]
    pub grid: Option<PathBuf>,
    /// Output JSON file.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
}

#[derive(Debug, Args)]
pub struct LpvCheckArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// LPV model JSON; default: build one on the default grid first.
    #[arg(long)]
    pub lpv: Option<PathBuf>,
    /// Directory for lpv_check.csv and the figure.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Largest accepted off-grid trim error of any control or attitude (deg).
    #[arg(long, default_value_t = crate::lpv_check::Tolerances::DEFAULT.trim_deg)]
    pub trim_tolerance_deg: f64,
    /// Largest accepted eigenvalue error, relative to |λ|.
    #[arg(long, default_value_t = crate::lpv_check::Tolerances::DEFAULT.eigen)]
    pub eigen_tolerance: f64,
    /// Largest accepted doublet response error, relative to the nonlinear peak.
    #[arg(long, default_value_t = crate::lpv_check::Tolerances::DEFAULT.doublet)]
    pub doublet_tolerance: f64,
    /// Doublet amplitude (deg, at most 5): smaller ones separate the LPV model's error from
    /// the nonlinear plant's own nonlinearity.
    #[arg(long, default_value_t = crate::lpv_doublets::DEFAULT_AMPLITUDE_DEG)]
    pub doublet_amplitude_deg: f64,
}

#[derive(Debug, Args)]
pub struct ModesArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// Airspeeds FROM:TO:STEP (m/s); a single speed is V:V:1.
    #[arg(long, default_value = "-10:68:1", allow_hyphen_values = true)]
    pub sweep: String,
    /// Rotor speed (rpm); default: the aircraft's schedule over airspeed.
    #[arg(long)]
    pub rotor_speed_rpm: Option<f64>,
    /// Full-order models (rotor inflow, rotor speed, engine and governor as states).
    #[arg(long)]
    pub full: bool,
    /// Directory for modes.csv and the figures.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Published-data file (TOML, the layout of `sim/validation/published.toml`); default: the
    /// built-in one.
    #[arg(long)]
    pub data: Option<std::path::PathBuf>,
    /// Directory for validation.csv, validation.json and the figures (PNG + SVG).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Print the report as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// Airspeed (m/s) of a single point model.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Rotor speed (rpm) of a single point model; default: the aircraft's schedule.
    #[arg(long)]
    pub rotor_speed_rpm: Option<f64>,
    /// Every point of the default scheduling grid (23 airspeeds × 2 rotor speeds).
    #[arg(long)]
    pub grid: bool,
    /// Every point of a grid file (`airspeed_m_s = [...]`, `rotor_speed_rpm = [...]`).
    #[arg(long)]
    pub grid_file: Option<std::path::PathBuf>,
    /// Full order: keep rotor inflow, rotor speed, engine and governor as states.
    #[arg(long)]
    pub full: bool,
    /// Directory for one CSV per model and linear_models.json.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct TrimArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// Airspeed (m/s) of a single trim.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// A sweep over airspeed instead, FROM:TO:STEP in m/s (e.g. -10:68:2).
    #[arg(long, allow_hyphen_values = true)]
    pub sweep: Option<String>,
    /// Rotor speed (rpm); default: the aircraft's schedule over airspeed.
    #[arg(long)]
    pub rotor_speed_rpm: Option<f64>,
    /// Climb rate (m/s, positive up).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub climb_rate: f64,
    /// Sideslip of the flight path (deg, positive: air from the right).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub sideslip_deg: f64,
    /// Altitude (m).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub altitude: f64,
    /// Directory for trim.csv (and the sweep's plots).
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Which aircraft: a built-in name or a TOML file.
#[derive(Debug, Args, Clone)]
pub struct AircraftArg {
    /// Aircraft: a built-in name (x3, lynx, bo105) or the path of an aircraft TOML file.
    #[arg(long, default_value = "x3")]
    pub aircraft: String,
}

#[derive(Debug, Args)]
pub struct LoadsArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// True airspeed along the flight path (m/s); negative flies backwards.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub speed: f64,
    /// Climb rate (m/s, positive up).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub climb_rate: f64,
    /// Sideslip of the flight path (deg, positive: air from the right).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub sideslip_deg: f64,
    /// Pressure altitude (m).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub altitude: f64,
    /// Pitch attitude (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub pitch_deg: f64,
    /// Roll attitude (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub roll_deg: f64,
    /// Rotor speed (rpm); default: the aircraft's schedule at this airspeed.
    #[arg(long)]
    pub rotor_speed_rpm: Option<f64>,
    /// Body roll rate p (deg/s), held.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub roll_rate_deg_s: f64,
    /// Body pitch rate q (deg/s), held.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub pitch_rate_deg_s: f64,
    /// Body yaw rate r (deg/s), held.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub yaw_rate_deg_s: f64,
    /// Main-rotor collective θ0 at the shaft centre (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub theta0_deg: f64,
    /// Lateral cyclic A1 (deg, positive tilts the disc right).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub a1_deg: f64,
    /// Longitudinal cyclic B1 (deg, positive tilts the disc forward).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub b1_deg: f64,
    /// Mean propeller pitch Pa (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub pa_deg: f64,
    /// Differential propeller pitch Pd (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub pd_deg: f64,
    /// Rudder δr (deg).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub delta_r_deg: f64,
    /// Trim first and use the trimmed controls and attitudes instead of the values given (the
    /// aircraft file's `[trim]` schedules resolve the redundant controls).
    #[arg(long)]
    pub trim: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// Physics step of the real-time factor (s); default: the nonlinear plant's own step in the
    /// air.
    #[arg(long)]
    pub dt: Option<f64>,
    /// Simulated seconds per measurement.
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// Also time every step and write a figure of the step times (`bench_step_time.png` and
    /// `.svg`) into this directory.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Skip the analysis figures (default-grid trim and linearisation, 79-speed modal sweep,
    /// the envelope on both plants, the step-accuracy comparison).
    #[arg(long)]
    pub skip_analysis: bool,
    /// Also compare these air steps (s, comma-separated) with the 0.5 ms reference, as the
    /// plant's own steps are (`step_study`: the envelope and the doublets at each, 2 ms near the
    /// ground).
    #[arg(long, value_name = "S,...", value_delimiter = ',')]
    pub step_study: Vec<f64>,
    /// Real-time factor of a peer flight model measured beside this run (e.g. a rotor-disc
    /// model on the same machine in the same minute); adds `nonlinear_over_peer` and
    /// `lpv_over_peer`.
    #[arg(long, value_name = "RTF")]
    pub peer_rtf: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct DesignGainsArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// LPV model JSON (from `lpv build`); default: build one on the default grid first.
    #[arg(long)]
    pub lpv: Option<PathBuf>,
    /// Output gains TOML file.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum ScasCommand {
    /// Closed-loop eigenvalues and broken-loop margins over −10…68 m/s on the LPV model and
    /// on fresh nonlinear linearisations (exit 1 when a threshold fails).
    Check(ScasCheckArgs),
}

#[derive(Debug, Args)]
pub struct ScasCheckArgs {
    #[command(flatten)]
    pub aircraft: AircraftArg,
    /// Gains TOML file; default: the aircraft's built-in gains.
    #[arg(long)]
    pub gains: Option<PathBuf>,
    /// LPV model JSON; default: build one on the default grid first.
    #[arg(long)]
    pub lpv: Option<PathBuf>,
    /// Directory for scas_check.csv and the figures.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Airspeed step of the nonlinear linearisations (m/s); 0 skips them.
    #[arg(long, default_value_t = 1.0)]
    pub nonlinear_step: f64,
}
