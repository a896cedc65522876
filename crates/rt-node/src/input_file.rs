//! The files a command reads, guarded: never the file it is about to write (under any name), and
//! read whole only up to [`MAX_INPUT_BYTES`], without blocking on a FIFO that has no writer.
//! Every reader of an input file goes through here, so the rules hold for all commands.

use std::io::Read as _;
use std::os::unix::fs::{MetadataExt as _, OpenOptionsExt as _};
use std::os::unix::io::AsRawFd as _;
use std::path::{Path, PathBuf};

/// The largest input read: a recording read whole takes up to about 3.6 times its file size in
/// memory (a CSV, which is streamed, well under one), so this keeps one under 4 GB, and a
/// device such as `/dev/zero` ends here instead of in an allocation failure.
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

/// An input file opened under the rules of this module, for [`read`] or to stream.
pub struct InputFile {
    path: PathBuf,
    file: std::fs::File,
    regular: bool,
}

/// Opens a file to read, refusing a regular file past [`MAX_INPUT_BYTES`] by its size. The file
/// is opened non-blocking, so a FIFO without a writer reads as empty instead of hanging in
/// `open`; reads block again after that, so a FIFO whose writer is slow is waited for.
pub fn open(path: &Path) -> Result<InputFile, InputFileError> {
    let failed = |cause| InputFileError::Read {
        path: path.to_path_buf(),
        cause,
    };
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
        .map_err(failed)?;
    let meta = file.metadata().map_err(failed)?;
    if meta.is_file() && meta.len() > MAX_INPUT_BYTES {
        return Err(InputFileError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    set_blocking(&file).map_err(failed)?;
    Ok(InputFile {
        path: path.to_path_buf(),
        file,
        regular: meta.is_file(),
    })
}

impl InputFile {
    /// Whether it is a regular file, whose size [`open`] has checked: one that may be streamed.
    pub fn is_regular(&self) -> bool {
        self.regular
    }

    /// Up to `n` bytes from the start; fewer only when the file is shorter.
    pub fn read_head(&mut self, n: usize) -> Result<Vec<u8>, InputFileError> {
        let mut head = Vec::with_capacity(n);
        (&mut self.file)
            .take(n as u64)
            .read_to_end(&mut head)
            .map_err(|cause| self.failed(cause))?;
        Ok(head)
    }

    /// The rest of the file appended to `head` (what was read before): the whole file, refused
    /// past [`MAX_INPUT_BYTES`] also when it is a device or a pipe.
    pub fn read_rest(mut self, mut head: Vec<u8>) -> Result<Vec<u8>, InputFileError> {
        if self.regular {
            let len = self.file.metadata().map_or(0, |m| m.len());
            head.reserve((len as usize).saturating_sub(head.len()));
        }
        let limit = (MAX_INPUT_BYTES + 1).saturating_sub(head.len() as u64);
        (&mut self.file)
            .take(limit)
            .read_to_end(&mut head)
            .map_err(|cause| self.failed(cause))?;
        if head.len() as u64 > MAX_INPUT_BYTES {
            return Err(InputFileError::TooLarge { path: self.path });
        }
        Ok(head)
    }

    /// The rest of a regular file, to read as a stream.
    pub fn into_stream(self) -> std::fs::File {
        self.file
    }

    fn failed(&self, cause: std::io::Error) -> InputFileError {
        InputFileError::Read {
            path: self.path.clone(),
            cause,
        }
    }
}

/// Reads a whole file (see [`open`] and [`InputFile::read_rest`]).
pub fn read(path: &Path) -> Result<Vec<u8>, InputFileError> {
    open(path)?.read_rest(Vec::new())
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
