//! Output files are written safely (docs/architecture.md §8), through the real binary in scratch
//! folders: a device node, a directory or a dangling link at the output path is refused and left as it
//! was; a file planted at the temporary name an older version would have used is never followed; a
//! signal while the output is being written leaves neither the temporary nor a partial target.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_planner-host");

fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("a scratch folder")
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// Asserts exit 1 and exactly one line on stderr; returns it.
fn fails_with_one_line(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(1), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(text.trim_end().lines().count(), 1, "one line expected: {text}");
    text
}

/// `mknod PATH c MAJOR MINOR`; `false` where this user may not make device nodes.
fn mknod_char(path: &Path, major: u32, minor: u32) -> bool {
    let made = Command::new("mknod")
        .arg(path)
        .args(["c", &major.to_string(), &minor.to_string()])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !made {
        eprintln!("skipped: this user cannot make device nodes (mknod needs root)");
    }
    made
}

fn is_char_device(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

#[test]
fn a_device_node_at_the_output_path_is_refused_and_kept() {
    let dir = scratch();
    // /dev/null (1, 3) and /dev/full (1, 7): replacing the first breaks the machine, "writing" to the
    // second must not report success.
    for (name, minor) in [("fakenull", 3), ("fakefull", 7)] {
        let node = dir.path().join(name);
        if !mknod_char(&node, 1, minor) {
            return;
        }
        for command in [&["compile", "--mode", "2d", "-o"][..], &["export-mdp", "--mode", "2d", "-o"][..]] {
            let out = Command::new(BIN).args(command).arg(&node).output().unwrap();
            let line = fails_with_one_line(&out);
            assert!(line.contains(name) && line.contains("not a regular file (a character device)"), "{line}");
            assert!(is_char_device(&node), "{name} is still the device node after {command:?}");
        }
    }
    assert_eq!(files_in(dir.path()), ["fakefull", "fakenull"]);
}

#[test]
fn a_directory_or_a_dangling_link_at_the_output_path_is_refused() {
    let dir = scratch();
    let sub = dir.path().join("out.bin");
    std::fs::create_dir(&sub).unwrap();
    let line =
        fails_with_one_line(&Command::new(BIN).args(["compile", "--mode", "2d", "-o"]).arg(&sub).output().unwrap());
    assert!(line.contains("a directory"), "{line}");
    let dangling = dir.path().join("dangling.bin");
    std::os::unix::fs::symlink(dir.path().join("missing/policy.bin"), &dangling).unwrap();
    let line = fails_with_one_line(
        &Command::new(BIN).args(["compile", "--mode", "2d", "-o"]).arg(&dangling).output().unwrap(),
    );
    assert!(line.contains("dangling.bin"), "{line}");
    assert_eq!(files_in(dir.path()), ["dangling.bin", "out.bin"]);
}

#[test]
fn a_link_planted_at_the_old_temporary_name_is_not_followed() {
    // The old temporary name was `.NAME.tmpPID`; `exec` keeps the shell's PID for the planner.
    let dir = scratch();
    std::fs::write(dir.path().join("victim.txt"), b"precious").unwrap();
    let status = Command::new("bash")
        .arg("-c")
        .arg(format!("ln -s victim.txt .x.bin.tmp$$; exec {BIN} compile --mode 2d -o x.bin"))
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(std::fs::read(dir.path().join("victim.txt")).unwrap(), b"precious");
    assert_eq!(&std::fs::read(dir.path().join("x.bin")).unwrap()[..4], b"AERO");
}

#[test]
fn a_signal_while_writing_leaves_no_temporary_and_no_target() {
    let dir = scratch();
    // The 2D export writes a few megabytes: catch the temporary while it exists, then send SIGTERM.
    for _attempt in 0..5 {
        let mut child = Command::new(BIN)
            .args(["export-mdp", "--mode", "2d", "-o", "mdp.npz"])
            .current_dir(dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let mut caught = false;
        while start.elapsed() < Duration::from_secs(120) {
            if files_in(dir.path()).iter().any(|n| n.starts_with(".mdp.npz.") && n.ends_with(".tmp")) {
                let killed = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
                caught = killed.success();
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        let status = child.wait().unwrap();
        // A signal that came after the rename finds a finished export (exit 0): not caught.
        if caught && !status.success() {
            assert_eq!(status.code(), Some(130), "the signal handler's exit status");
            assert_eq!(files_in(dir.path()), Vec::<String>::new(), "nothing left behind");
            return;
        }
        // The export finished before the temporary was seen: try again on a clean folder.
        let _ = std::fs::remove_file(dir.path().join("mdp.npz"));
    }
    panic!("the temporary file was never seen while the export was running");
}
