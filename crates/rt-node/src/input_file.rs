//! The files a command reads, guarded: never the file it is about to write (under any name), and
//! read whole only up to [`MAX_INPUT_BYTES`], without blocking on a FIFO that has no writer.
//! Every reader of a whole input file goes through here, so the rules hold for all commands.

use std::io::Read as _;
use std::os::unix::fs::{MetadataExt as _, OpenOptionsExt as _};
use std::os::unix::io::AsRawFd as _;
use std::path::{Path, PathBuf};

/// The largest input read whole: a recording in memory takes about 3.6 times its file size, so
/// this keeps one under 4 GB, and a device such as `/dev/zero` ends here instead of in an
/// allocation failure.
pub const MAX_INPUT_BYTES: u64 = 1 << 30;

/// Why an input file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum InputFileError {
    /// `cause` is part of the message, not a `source()`, so a chain printer shows it once.
    #[error("{}: cannot read: {cause}", path.display())]
    Read {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{}: larger than the input limit of {MAX_INPUT_BYTES} bytes (1 GiB)", path.display())]
    TooLarge { path: PathBuf },
    #[error("{}: not UTF-8 text (from byte {valid_up_to})", path.display())]
    NotText { path: PathBuf, valid_up_to: usize },
    #[error("{}: is the input {}; refusing to overwrite it", output.display(), input.display())]
    OutputIsInput { output: PathBuf, input: PathBuf },
}

/// Refuses an `output` that is one of `inputs`: the same file by device and inode, so another
/// spelling of the path, a symlink or a hard link are caught too. An output that does not exist
/// yet is no input.
pub fn refuse_overwrite<'a>(
    output: &Path,
    inputs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), InputFileError> {
    let Ok(out) = std::fs::metadata(output) else {
        return Ok(());
    };
    for input in inputs {
        if let Ok(meta) = std::fs::metadata(input) {
            if (meta.dev(), meta.ino()) == (out.dev(), out.ino()) {
                return Err(InputFileError::OutputIsInput {
                    output: output.to_path_buf(),
                    input: input.to_path_buf(),
                });
            }
        }
    }
    Ok(())
}

/// Reads a whole file, refusing one past [`MAX_INPUT_BYTES`]: a regular file by its size before
/// reading, anything else (a device, a pipe) once it has delivered that much. The file is opened
/// non-blocking, so a FIFO without a writer reads as empty instead of hanging in `open`.
pub fn read(path: &Path) -> Result<Vec<u8>, InputFileError> {
    let failed = |cause| InputFileError::Read {
        path: path.to_path_buf(),
        cause,
    };
    let too_large = || InputFileError::TooLarge {
        path: path.to_path_buf(),
    };
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(failed)?;
    let meta = file.metadata().map_err(failed)?;
    if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
        return Err(too_large());
    }
    // Reads block again: a FIFO whose writer is slow is waited for, not taken as empty.
    set_blocking(&file).map_err(failed)?;
    let mut bytes = Vec::with_capacity(if meta.is_file() {
        meta.len() as usize
    } else {
        0
    });
    file.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(failed)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(too_large());
    }
    Ok(bytes)
}

/// [`read`] for a text file.
pub fn read_text(path: &Path) -> Result<String, InputFileError> {
    String::from_utf8(read(path)?).map_err(|e| InputFileError::NotText {
        path: path.to_path_buf(),
        valid_up_to: e.utf8_error().valid_up_to(),
    })
}

fn set_blocking(file: &std::fs::File) -> std::io::Result<()> {
    let fd = file.as_raw_fd();
    // SAFETY: fcntl(2) on a descriptor `file` owns; F_GETFL and F_SETFL touch only its flags.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    // SAFETY: as above.
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}
