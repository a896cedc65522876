//! The files a command reads, guarded: never the file it is about to write, under any name.

use std::os::unix::fs::MetadataExt as _;
use std::path::{Path, PathBuf};

/// Why an input file cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum InputFileError {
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
