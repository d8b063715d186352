//! Input files read with bounds: only a regular file (not a device, a pipe or a folder), no larger
//! than a stated size, read no further than that size even if it grows meanwhile. Every file the
//! fleet reads (scenario, mine, section, campaign, configuration) goes through [`read_bounded`],
//! so `/dev/zero` or a gigabyte file is refused at once, naming the limit.

use std::io::Read;
use std::path::Path;

pub use stinger_proto::limits::{MAX_CONFIG_FILE_BYTES, MAX_SECTIONS_FILE_BYTES};

/// Why an input file was not read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InputFileError {
    /// The operating system could not open or read it.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The path given.
        path: String,
        /// The system's words.
        reason: String,
    },
    /// It is a device, a pipe, a socket or a folder.
    #[error("{path} is not a regular file ({kind}); give a file")]
    NotRegular {
        /// The path given.
        path: String,
        /// What it is instead.
        kind: &'static str,
    },
    /// It is larger than allowed.
    #[error("{path} is {size} bytes; the limit is {limit} bytes")]
    TooLarge {
        /// The path given.
        path: String,
        /// Its size (at least), bytes.
        size: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// It is not UTF-8 text.
    #[error("{path} is not UTF-8 text")]
    NotText {
        /// The path given.
        path: String,
    },
}

fn kind(t: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if t.is_dir() {
        "a folder"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else if t.is_fifo() {
        "a pipe"
    } else if t.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

/// The text of the regular file at `path` (symbolic links followed), at most `limit` bytes.
pub fn read_bounded(path: &Path, limit: u64) -> Result<String, InputFileError> {
    let shown = path.display().to_string();
    let io = |e: std::io::Error| InputFileError::Io {
        path: shown.clone(),
        reason: e.to_string(),
    };
    // Looked at before opening: opening a pipe would wait for a writer.
    let check = |meta: std::fs::Metadata| {
        if !meta.is_file() {
            return Err(InputFileError::NotRegular {
                path: shown.clone(),
                kind: kind(meta.file_type()),
            });
        }
        if meta.len() > limit {
            return Err(InputFileError::TooLarge {
                path: shown.clone(),
                size: meta.len(),
                limit,
            });
        }
        Ok(())
    };
    check(std::fs::metadata(path).map_err(io)?)?;
    let file = std::fs::File::open(path).map_err(io)?;
    // Again on what was opened: the path may have been swapped in between.
    check(file.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(InputFileError::TooLarge {
            path: shown,
            size: bytes.len() as u64,
            limit,
        });
    }
    String::from_utf8(bytes).map_err(|_| InputFileError::NotText { path: shown })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("stinger-input-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_device_a_folder_and_a_pipe_are_refused_at_once() {
        let e = read_bounded(Path::new("/dev/zero"), 1024).unwrap_err();
        assert!(
            matches!(
                e,
                InputFileError::NotRegular {
                    kind: "a device",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("/dev/zero"), "{e}");
        let d = dir("kinds");
        let e = read_bounded(&d, 1024).unwrap_err();
        assert!(
            matches!(
                e,
                InputFileError::NotRegular {
                    kind: "a folder",
                    ..
                }
            ),
            "{e}"
        );
        // A pipe with no writer: opening it would block; it must be refused without opening.
        let fifo = d.join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = read_bounded(&fifo, 1024).unwrap_err();
            assert!(
                matches!(e, InputFileError::NotRegular { kind: "a pipe", .. }),
                "{e}"
            );
        }
        // A link to a device is judged by what it points to.
        let link = d.join("zero");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
        assert!(matches!(
            read_bounded(&link, 1024),
            Err(InputFileError::NotRegular { .. })
        ));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn a_file_over_the_limit_is_refused_naming_both_sizes_and_one_at_it_is_read() {
        let d = dir("size");
        let f = d.join("big.toml");
        std::fs::write(&f, vec![b'#'; 2048]).unwrap();
        let e = read_bounded(&f, 2047).unwrap_err();
        assert_eq!(
            e,
            InputFileError::TooLarge {
                path: f.display().to_string(),
                size: 2048,
                limit: 2047
            }
        );
        assert!(e.to_string().contains("2047"), "{e}");
        assert_eq!(read_bounded(&f, 2048).unwrap().len(), 2048);
        std::fs::write(&f, [0xff, 0xfe]).unwrap();
        assert!(matches!(
            read_bounded(&f, 10),
            Err(InputFileError::NotText { .. })
        ));
        let e = read_bounded(&d.join("missing"), 10).unwrap_err();
        assert!(matches!(e, InputFileError::Io { .. }), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
