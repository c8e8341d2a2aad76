//! One server per service: [`ServiceOwner`] is an advisory lock per iceoryx2 service name,
//! held for the server's lifetime, that records which store it serves. A second `serve` on a
//! live name is refused with the first one's pid and store (iceoryx2 would let two servers
//! share the service, and clients were then answered by either store at random). The kernel
//! drops the lock when the process dies, kill -9 included, so a stale file never blocks.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Why a service cannot be claimed.
#[derive(Debug, thiserror::Error)]
pub enum OwnerError {
    #[error("service `{service}` is already served by {holder}: stop that server or pick another --service")]
    Taken { service: String, holder: String },
    #[error("service lock {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The claim on a service name; released on drop.
#[derive(Debug)]
pub struct ServiceOwner {
    _file: File,
    path: PathBuf,
}

/// The lock file of `service` (in the temporary directory, the name's unsafe bytes as `_`).
pub fn lock_path(service: &str) -> PathBuf {
    let safe: String = service
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    std::env::temp_dir().join(format!("graspdb-serve-{safe}.lock"))
}

impl ServiceOwner {
    /// Claims `service` for a server of `store`.
    pub fn claim(service: &str, store: &Path) -> Result<ServiceOwner, OwnerError> {
        let path = lock_path(service);
        let io = |source| OwnerError::Io {
            path: path.clone(),
            source,
        };
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(io)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim().replace('\n', ", ");
                return Err(OwnerError::Taken {
                    service: service.to_string(),
                    holder: if holder.is_empty() {
                        "another graspdb serve".to_string()
                    } else {
                        holder
                    },
                });
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        let store = store.canonicalize().unwrap_or_else(|_| store.to_path_buf());
        file.set_len(0)
            .and_then(|_| file.rewind())
            .and_then(|_| {
                writeln!(
                    file,
                    "pid {} serving store {}",
                    std::process::id(),
                    store.display()
                )
            })
            .map_err(io)?;
        Ok(ServiceOwner { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_claim_on_a_live_name_is_refused_naming_the_store() {
        let name = format!("owner-test-{}", std::process::id());
        let store = std::env::temp_dir();
        let first = ServiceOwner::claim(&name, &store).unwrap();
        let e = ServiceOwner::claim(&name, Path::new("/elsewhere")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains(&name) && msg.contains("serving store"),
            "{msg}"
        );
        drop(first);
        ServiceOwner::claim(&name, &store).unwrap();
    }
}
