//! Writing output files atomically: into a fresh temporary file beside the target, then a rename, so
//! that a failure never leaves a half-written file behind and never touches another file
//! (docs/architecture.md §8).
//!
//! The rules, in the order they are applied:
//! - **The target is absent or a regular file.** A device node, a FIFO, a directory or a socket is
//!   refused before anything is written: renaming over `/dev/null` would replace the device with a
//!   regular file, and "writing" to a full device would succeed on the rename. A symbolic link is
//!   followed to its final target, which the rename then replaces (the link itself stays); a dangling
//!   link is refused.
//! - **The temporary is new and unpredictable**: created with `O_CREAT | O_EXCL` under a random name
//!   (the `tempfile` crate), so a planted file or symlink at a guessed name cannot be followed, and with
//!   the permissions a plain `File::create` would give (0666 less the umask).
//! - **Every step is checked**: each write, the flush, `fsync` of the file, the rename, and `fsync` of
//!   the folder (so the rename itself survives a power cut). On any error the temporary is removed and
//!   the target is untouched.
//! - **A signal does not leave the temporary behind**: the binary calls
//!   [`remove_temporaries_on_signal`] once; on SIGINT, SIGTERM or SIGHUP every temporary still being
//!   written is removed before the process exits with status 130.
//! - **A key is created, never replaced**: [`create_atomically`] gives the file its own mode (0600
//!   for a secret key) and links it into place only where no file exists.

use std::fs::{File, Permissions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

/// The temporaries being written now, removed by the signal handler.
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The exit status after a signal removed the temporaries (128 + SIGINT, the shell's convention).
pub const SIGNAL_EXIT_STATUS: i32 = 130;

/// Checks that `path` may be replaced (see the module doc) and returns the path the rename must
/// replace: `path` itself, or the final target of a symbolic link. Call it before expensive work so
/// that a bad output path is refused at once; [`write_atomically`] calls it again.
pub fn check_target(path: &Path) -> io::Result<PathBuf> {
    let resolved = match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return new_file(path),
        Err(e) => return Err(e),
        Ok(meta) if meta.file_type().is_symlink() => std::fs::canonicalize(path)
            .map_err(|e| io::Error::new(e.kind(), format!("a symbolic link whose target cannot be resolved ({e})")))?,
        Ok(_) => path.to_path_buf(),
    };
    let meta = match std::fs::metadata(&resolved) {
        Err(e) if e.kind() == io::ErrorKind::NotFound => return new_file(&resolved),
        other => other?,
    };
    if meta.is_file() {
        Ok(resolved)
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("not a regular file ({}); refusing to replace it", kind_of(&meta.file_type())),
        ))
    }
}

/// A file to be created: its folder must exist, or the write would fail only after the work.
fn new_file(path: &Path) -> io::Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(path.to_path_buf()),
        Ok(_) => Err(io::Error::new(io::ErrorKind::NotADirectory, format!("{} is not a folder", dir.display()))),
        Err(e) => Err(io::Error::new(e.kind(), format!("the folder {} cannot be used ({e})", dir.display()))),
    }
}

/// What a non-regular file is, in words.
fn kind_of(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_dir() {
        "a directory"
    } else if kind.is_char_device() {
        "a character device"
    } else if kind.is_block_device() {
        "a block device"
    } else if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_socket() {
        "a socket"
    } else {
        "not a regular file"
    }
}

/// Writes `path` by calling `fill` on a new temporary file in the same folder, then renaming it into
/// place (the rules of the module doc). On any error the temporary file is removed and `path` is
/// untouched.
pub fn write_atomically<T>(path: &Path, fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<T>) -> io::Result<T> {
    let target = check_target(path)?;
    write_via_temporary(&target, default_permissions(), true, fill)
}

/// Creates `path`, which must not exist, the way [`write_atomically`] writes (a temporary beside it,
/// every step checked), with the permission bits `mode` (less the umask): for a secret key, `0o600`.
/// The temporary is linked into place only if `path` is still absent (`persist_noclobber`: a
/// no-replace rename), so an existing file, or one created meanwhile, is never replaced; that is an
/// error of kind `AlreadyExists`.
pub fn create_atomically<T>(
    path: &Path,
    mode: u32,
    fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<T>,
) -> io::Result<T> {
    use std::os::unix::fs::PermissionsExt;
    if std::fs::symlink_metadata(path).is_ok() {
        return Err(io::Error::new(io::ErrorKind::AlreadyExists, "already exists; refusing to replace it"));
    }
    let target = new_file(path)?;
    write_via_temporary(&target, Permissions::from_mode(mode), false, fill)
}

/// The temporary, the fill, the checks and the rename (or the no-replace link) of both writers.
fn write_via_temporary<T>(
    target: &Path,
    permissions: Permissions,
    replace: bool,
    fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<T>,
) -> io::Result<T> {
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = target.file_name().ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not a file path"))?;
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.to_string_lossy()))
        .suffix(".tmp")
        .permissions(permissions)
        .tempfile_in(&dir)?;
    let tmp_path = tmp.path().to_path_buf();
    pending().push(tmp_path.clone());
    // `NamedTempFile` removes the file when dropped, so every early return below cleans up.
    let result = (|| {
        let mut out = BufWriter::new(tmp.reopen()?);
        let value = fill(&mut out)?;
        out.flush()?;
        out.get_ref().sync_all()?;
        drop(out);
        if replace {
            tmp.persist(target).map_err(|e| e.error)?;
        } else {
            tmp.persist_noclobber(target).map_err(|e| e.error)?;
        }
        File::open(&dir)?.sync_all()?;
        Ok(value)
    })();
    pending().retain(|p| p != &tmp_path);
    result
}

/// `0666` (less the umask, which `open` applies), what `File::create` gives.
fn default_permissions() -> Permissions {
    use std::os::unix::fs::PermissionsExt;
    Permissions::from_mode(0o666)
}

/// The pending list, even if a thread panicked while holding it (the list stays valid).
fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Removes every temporary still being written (what the signal handler does before it exits).
pub fn remove_temporaries() {
    for path in pending().drain(..) {
        let _ = std::fs::remove_file(path);
    }
}

/// Installs, once, a handler for SIGINT, SIGTERM and SIGHUP that removes the temporaries being
/// written and exits with [`SIGNAL_EXIT_STATUS`]. Without it a signal between the first write and the
/// rename would leave `.NAME.XXXXXX.tmp` behind.
pub fn remove_temporaries_on_signal() -> Result<(), ctrlc::Error> {
    static INSTALLED: OnceLock<Result<(), String>> = OnceLock::new();
    let installed = INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            remove_temporaries();
            std::process::exit(SIGNAL_EXIT_STATUS);
        })
        .map_err(|e| e.to_string())
    });
    match installed {
        Ok(()) => Ok(()),
        Err(_) => Err(ctrlc::Error::MultipleHandlers),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pending list is global: the tests that write run one at a time.
    fn serial() -> std::sync::MutexGuard<'static, ()> {
        static SERIAL: Mutex<()> = Mutex::new(());
        SERIAL.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    fn scratch() -> tempfile::TempDir {
        tempfile::tempdir().expect("a scratch folder")
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        names
    }

    #[test]
    fn writes_a_new_file_and_replaces_a_regular_one() {
        let _serial = serial();
        let dir = scratch();
        let path = dir.path().join("t.bin");
        write_atomically(&path, |out| out.write_all(b"one")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"one");
        write_atomically(&path, |out| out.write_all(b"two")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"two");
        assert_eq!(entries(dir.path()), ["t.bin"]);
    }

    #[test]
    fn a_failed_fill_leaves_the_target_and_no_temporary() {
        let _serial = serial();
        let dir = scratch();
        let path = dir.path().join("t.bin");
        std::fs::write(&path, b"old").unwrap();
        let err = write_atomically(&path, |out| {
            out.write_all(b"half")?;
            out.flush()?;
            Err::<(), _>(io::Error::other("disk full"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "disk full");
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(entries(dir.path()), ["t.bin"]);
    }

    #[test]
    fn refuses_a_directory_and_a_dangling_link_and_follows_a_link() {
        let _serial = serial();
        let dir = scratch();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let err = write_atomically(&sub, |out| out.write_all(b"x")).unwrap_err();
        assert!(err.to_string().contains("a directory"), "{err}");

        let missing = dir.path().join("no-such-folder/t.bin");
        let err = check_target(&missing).unwrap_err();
        assert!(err.to_string().contains("no-such-folder"), "{err}");

        let dangling = dir.path().join("dangling.bin");
        std::os::unix::fs::symlink(dir.path().join("nowhere/x"), &dangling).unwrap();
        assert!(write_atomically(&dangling, |out| out.write_all(b"x")).is_err());

        let real = dir.path().join("real.bin");
        std::fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.bin");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomically(&link, |out| out.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&real).unwrap(), b"new");
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    }

    #[test]
    fn create_atomically_sets_the_mode_and_never_replaces() {
        use std::os::unix::fs::PermissionsExt;
        let _serial = serial();
        let dir = scratch();
        let path = dir.path().join("secret");
        create_atomically(&path, 0o600, |out| out.write_all(b"key")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"key");
        assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o600);
        let err = create_atomically(&path, 0o600, |out| out.write_all(b"other")).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&path).unwrap(), b"key");
        // A file that appears while the temporary is written is not replaced either.
        let late = dir.path().join("late");
        let err = create_atomically(&late, 0o600, |out| {
            std::fs::write(&late, b"first")?;
            out.write_all(b"second")
        })
        .unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&late).unwrap(), b"first");
        assert_eq!(entries(dir.path()), ["late", "secret"]);
    }

    #[test]
    fn remove_temporaries_removes_what_is_being_written() {
        let _serial = serial();
        let dir = scratch();
        let path = dir.path().join("t.bin");
        let (mut during, mut after) = (Vec::new(), Vec::new());
        let result = write_atomically(&path, |out| {
            out.write_all(b"partial")?;
            out.flush()?;
            during = entries(dir.path());
            remove_temporaries(); // what the signal handler does before it exits
            after = entries(dir.path());
            Ok(())
        });
        assert_eq!(during.len(), 1, "{during:?}");
        assert!(during[0].starts_with(".t.bin.") && during[0].ends_with(".tmp"), "{during:?}");
        assert_eq!(after, Vec::<String>::new());
        // The rename then fails (its source is gone): nothing is left, not even the target.
        assert!(result.is_err());
        assert_eq!(entries(dir.path()), Vec::<String>::new());
    }
}
