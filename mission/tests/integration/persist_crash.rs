//! Crash safety of `persist::write_atomic`: a child process rewrites one file in a tight loop
//! and is killed (SIGKILL) at an arbitrary moment, many times over; after every kill the file
//! must hold one whole version, never a torn one.
//!
//! The child is this test binary itself, re-run to run the ignored `writer_child` (the writing
//! loop) with the file to write in an environment variable; it is never a test of its own.

use mission::persist::write_atomic;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::Duration;

const WRITER_ENV: &str = "PERSIST_CRASH_WRITER_FILE";
/// Kills per run.
const KILLS: usize = 40;
/// Payload size (bytes): large enough that a torn write would be seen.
const PAYLOAD_BYTES: usize = 256 * 1024;

/// Version `n` of the file: a header and a trailer naming the version around a filler.
fn payload(n: u64) -> Vec<u8> {
    let mut v = format!("BEGIN {n:020}\n").into_bytes();
    v.resize(PAYLOAD_BYTES - 26, b'a' + (n % 26) as u8);
    v.extend(format!("\nEND {n:020}\n").into_bytes());
    v
}

/// Whether `bytes` is exactly one version.
fn is_whole(bytes: &[u8]) -> bool {
    let text = String::from_utf8_lossy(bytes);
    let Some(n) = text
        .strip_prefix("BEGIN ")
        .and_then(|t| t.get(..20))
        .and_then(|d| d.parse::<u64>().ok())
    else {
        return false;
    };
    bytes == payload(n).as_slice()
}

/// The writing loop, run as the child of `a_writer_killed_at_any_moment_leaves_a_whole_file`
/// (ignored otherwise: alone it would have nothing to check). It writes until killed; a
/// failed write ends it with a panic, which the parent sees as an exit instead of the kill.
#[test]
#[ignore = "the child process of a_writer_killed_at_any_moment_leaves_a_whole_file"]
fn writer_child() {
    let file = std::env::var(WRITER_ENV)
        .unwrap_or_else(|_| panic!("{WRITER_ENV} names the file to write (set by the parent)"));
    let path = PathBuf::from(file);
    for n in 1.. {
        write_atomic(&path, &payload(n)).unwrap();
    }
}

#[test]
fn a_writer_killed_at_any_moment_leaves_a_whole_file() {
    let dir = std::env::temp_dir().join(format!("persist-crash-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state.bin");
    write_atomic(&path, &payload(0)).unwrap();
    let exe = std::env::current_exe().unwrap();
    // A fixed sequence of kill delays between 1 and 30 ms (a linear congruential generator),
    // so that the run is repeatable.
    let mut lcg: u64 = 12_345;
    let mut versions_seen = std::collections::BTreeSet::new();
    for _ in 0..KILLS {
        lcg = lcg.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        let delay_ms = 1 + (lcg >> 33) % 30;
        let mut child = Command::new(&exe)
            .args([
                "--exact",
                "persist_crash::writer_child",
                "--ignored",
                "--test-threads",
                "1",
            ])
            .env(WRITER_ENV, &path)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap();
        let status = child.wait().unwrap();
        // Killed while writing, not ended by a failed write (or by not running the loop).
        assert_eq!(
            status.signal(),
            Some(9),
            "the writer ended on its own before the kill at {delay_ms} ms: {status}"
        );
        let bytes = std::fs::read(&path).unwrap();
        assert!(is_whole(&bytes), "torn file after a kill at {delay_ms} ms");
        versions_seen.insert(bytes[6..26].to_vec());
    }
    // The kills landed at different points of the writing loop.
    assert!(versions_seen.len() > 1, "the writer never got to write");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_torn_file_detector_detects_a_torn_file() {
    let mut torn = payload(3);
    torn.truncate(PAYLOAD_BYTES / 2);
    assert!(!is_whole(&torn));
    assert!(is_whole(&payload(3)));
}
