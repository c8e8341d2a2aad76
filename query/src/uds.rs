//! The Unix-domain-socket baseline: the same queries answered by the same [`answer`] function,
//! carried as bincode 2 (serde) frames over a stream socket, in one of two wait disciplines
//! ([`UdsWait`]), so that each iceoryx2 wait mode has its like-for-like socket counterpart:
//! - `Blocking` (against iceoryx2 block/hybrid): one server thread per connection, blocking
//!   reads on both sides; the kernel wakes the reader.
//! - `BusyPoll` (against iceoryx2 spin): one server thread polls every connection's
//!   non-blocking `recv` in turn, as the iceoryx2 server polls its one port, and the client
//!   polls its own; both spin, then yield (the same [`graspdb_client::wait::Backoff`] the iceoryx2
//!   peers use), so neither side sleeps in the kernel.
//!
//! Frame: a little-endian `u32` length, then the bincode (`config::standard()`, serde) encoding
//! of a [`QueryRequest`] or a [`UdsReply`]: the shared-memory types themselves, names written
//! at their length (`graspdb_schema::ipc`'s serde form). Requests are decoded with a size limit.

use crate::answer::answer;
use crate::index::GraspIndex;
use graspdb_client::wait::Backoff;
use graspdb_schema::ipc::{QueryReply, QueryRequest, ReplyGrasp, Status};
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Largest accepted frame (a request is ~80 bytes, a reply of 10 grasps ~1.6 KiB, of
/// `MAX_K` ~5.3 KiB).
pub const MAX_FRAME: usize = 64 * 1024;

/// A reply on the socket: the header of the [`QueryReply`] and the grasps it carries (a reply
/// grasp as the shared memory holds it, serialised as `ReplyGrasp`'s serde form). A
/// describe-hand request gets the header alone (no hand description): the baseline is for
/// grasp queries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UdsReply {
    pub request_id: u64,
    pub status: u32,
    pub detail: u32,
    pub generation: u64,
    pub matched: u32,
    /// How many of each grasp's `joints` are meaningful (`ReplyGrasp::joints(joint_count)`).
    pub joint_count: u32,
    pub grasps: Vec<ReplyGrasp>,
}

/// A socket failure, naming the socket path.
#[derive(Debug, thiserror::Error)]
pub enum UdsError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: bad frame: {reason}")]
    Frame { path: PathBuf, reason: String },
}

impl UdsReply {
    fn from_reply(r: &QueryReply) -> UdsReply {
        UdsReply {
            request_id: r.request_id,
            status: r.status,
            detail: r.detail,
            generation: r.generation,
            matched: r.matched,
            joint_count: r.joint_count,
            grasps: r.grasps().to_vec(),
        }
    }
}

fn config() -> bincode::config::Configuration<
    bincode::config::LittleEndian,
    bincode::config::Varint,
    bincode::config::Limit<MAX_FRAME>,
> {
    bincode::config::standard().with_limit::<MAX_FRAME>()
}

fn read_frame(s: &mut UnixStream, buf: &mut Vec<u8>) -> std::io::Result<bool> {
    let mut len = [0u8; 4];
    match s.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(false),
        Err(e) => return Err(e),
    }
    let n = u32::from_le_bytes(len) as usize;
    if n > MAX_FRAME {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("frame of {n} bytes exceeds {MAX_FRAME}"),
        ));
    }
    buf.resize(n, 0);
    s.read_exact(buf)?;
    Ok(true)
}

fn write_frame(s: &mut UnixStream, payload: &[u8], out: &mut Vec<u8>) -> std::io::Result<()> {
    out.clear();
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    s.write_all(out)
}

/// How the socket peers wait for data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UdsWait {
    /// Blocking `recv`: the kernel wakes the reader.
    #[default]
    Blocking,
    /// Non-blocking `recv` polled in a loop (spin, then yield).
    BusyPoll,
}

impl std::fmt::Display for UdsWait {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            UdsWait::Blocking => "blocking",
            UdsWait::BusyPoll => "busy-poll",
        })
    }
}

/// A running socket server (blocking: one accept thread, one thread per connection;
/// busy-poll: one thread that accepts and serves every connection).
pub struct UdsServer {
    path: PathBuf,
    stop: Arc<AtomicBool>,
    accept: Option<JoinHandle<()>>,
}

impl UdsServer {
    /// Binds `path` (removing a stale socket file) and serves `index` until dropped, with
    /// blocking reads.
    pub fn start(path: &Path, index: Arc<GraspIndex>) -> Result<UdsServer, UdsError> {
        UdsServer::start_with(path, index, UdsWait::Blocking)
    }

    /// [`UdsServer::start`] in the given wait discipline.
    pub fn start_with(
        path: &Path,
        index: Arc<GraspIndex>,
        wait: UdsWait,
    ) -> Result<UdsServer, UdsError> {
        let io = |source| UdsError::Io {
            path: path.to_path_buf(),
            source,
        };
        if path.exists() {
            std::fs::remove_file(path).map_err(io)?;
        }
        let listener = UnixListener::bind(path).map_err(io)?;
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        if wait == UdsWait::BusyPoll {
            listener.set_nonblocking(true).map_err(io)?;
            let poller = std::thread::Builder::new()
                .name("graspdb-uds-poll".into())
                .spawn(move || busy_poll_server(&listener, &index, &stop2))
                .map_err(io)?;
            return Ok(UdsServer {
                path: path.to_path_buf(),
                stop,
                accept: Some(poller),
            });
        }
        let accept = std::thread::Builder::new()
            .name("graspdb-uds-accept".into())
            .spawn(move || {
                for conn in listener.incoming() {
                    if stop2.load(Ordering::Relaxed) {
                        break;
                    }
                    let Ok(conn) = conn else { continue };
                    let index = index.clone();
                    let _ = std::thread::Builder::new()
                        .name("graspdb-uds-conn".into())
                        .spawn(move || serve_connection(conn, &index));
                }
            })
            .map_err(io)?;
        Ok(UdsServer {
            path: path.to_path_buf(),
            stop,
            accept: Some(accept),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for UdsServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // Wake the accept loop so it sees `stop`.
        let _ = UnixStream::connect(&self.path);
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
        let _ = std::fs::remove_file(&self.path);
    }
}

/// The encoded reply to one request frame (`None` only if the reply cannot be encoded).
fn reply_to(frame: &[u8], index: &GraspIndex) -> Option<Vec<u8>> {
    let decoded: Result<(QueryRequest, usize), _> =
        bincode::serde::decode_from_slice(frame, config());
    let mut reply = QueryReply::empty(0, Status::Ok);
    match decoded {
        // `answer` validates, so a name that did not fit is refused as over shared memory.
        Ok((req, _)) => answer(Some(index), &req, &mut reply),
        Err(_) => reply.status = Status::BadRequest as u32,
    }
    bincode::serde::encode_to_vec(UdsReply::from_reply(&reply), config()).ok()
}

fn serve_connection(mut conn: UnixStream, index: &GraspIndex) {
    let mut buf = Vec::with_capacity(512);
    let mut out = Vec::with_capacity(8192);
    loop {
        match read_frame(&mut conn, &mut buf) {
            Ok(true) => {}
            _ => return,
        }
        let Some(bytes) = reply_to(&buf, index) else {
            return;
        };
        if write_frame(&mut conn, &bytes, &mut out).is_err() {
            return;
        }
    }
}

/// One connection of the busy-poll server: bytes received so far that do not yet make a
/// whole frame.
struct Polled {
    conn: UnixStream,
    pending: Vec<u8>,
}

/// Reads what `conn` has now without blocking, answers every whole frame, and says whether the
/// connection is still usable.
fn poll_connection(
    p: &mut Polled,
    index: &GraspIndex,
    chunk: &mut [u8],
    out: &mut Vec<u8>,
) -> Result<usize, ()> {
    let mut answered = 0;
    loop {
        match p.conn.read(chunk) {
            Ok(0) => return Err(()),
            Ok(n) => p.pending.extend_from_slice(chunk.get(..n).ok_or(())?),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(_) => return Err(()),
        }
    }
    while p.pending.len() >= 4 {
        let len =
            u32::from_le_bytes([p.pending[0], p.pending[1], p.pending[2], p.pending[3]]) as usize;
        if len > MAX_FRAME {
            return Err(());
        }
        if p.pending.len() < 4 + len {
            break;
        }
        let bytes = reply_to(&p.pending[4..4 + len], index).ok_or(())?;
        p.pending.drain(..4 + len);
        // The reply is written whole (a short write on a non-blocking socket is retried).
        write_all_nonblocking(&mut p.conn, &bytes, out).map_err(|_| ())?;
        answered += 1;
    }
    Ok(answered)
}

fn write_all_nonblocking(
    s: &mut UnixStream,
    payload: &[u8],
    out: &mut Vec<u8>,
) -> std::io::Result<()> {
    out.clear();
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(payload);
    let mut sent = 0;
    let mut backoff = Backoff::default();
    while sent < out.len() {
        match s.write(&out[sent..]) {
            Ok(0) => return Err(std::io::ErrorKind::WriteZero.into()),
            Ok(n) => sent += n,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => backoff.snooze(),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// The busy-poll server: one thread accepting (non-blocking) and polling every connection.
fn busy_poll_server(listener: &UnixListener, index: &GraspIndex, stop: &AtomicBool) {
    let mut conns: Vec<Polled> = Vec::new();
    let mut chunk = vec![0u8; 8192];
    let mut out = Vec::with_capacity(8192);
    let mut backoff = Backoff::default();
    let mut turns: u32 = 0;
    while !stop.load(Ordering::Relaxed) {
        turns = turns.wrapping_add(1);
        let mut served = 0;
        // New connections are rare: look for them every 64 turns, or when idle.
        if turns.is_multiple_of(64) || conns.is_empty() {
            while let Ok((conn, _)) = listener.accept() {
                if conn.set_nonblocking(true).is_ok() {
                    conns.push(Polled {
                        conn,
                        pending: Vec::with_capacity(512),
                    });
                }
            }
        }
        conns.retain_mut(|p| match poll_connection(p, index, &mut chunk, &mut out) {
            Ok(n) => {
                served += n;
                true
            }
            Err(()) => false,
        });
        if served > 0 {
            backoff.reset();
        } else {
            backoff.snooze();
        }
    }
}

/// A socket client.
pub struct UdsClient {
    path: PathBuf,
    stream: UnixStream,
    wait: UdsWait,
    buf: Vec<u8>,
    out: Vec<u8>,
}

impl UdsClient {
    /// Connects with blocking reads.
    pub fn connect(path: &Path) -> Result<UdsClient, UdsError> {
        UdsClient::connect_with(path, UdsWait::Blocking)
    }

    /// Connects in the given wait discipline.
    pub fn connect_with(path: &Path, wait: UdsWait) -> Result<UdsClient, UdsError> {
        let io = |source| UdsError::Io {
            path: path.to_path_buf(),
            source,
        };
        let stream = UnixStream::connect(path).map_err(io)?;
        if wait == UdsWait::BusyPoll {
            stream.set_nonblocking(true).map_err(io)?;
        }
        Ok(UdsClient {
            path: path.to_path_buf(),
            stream,
            wait,
            buf: Vec::with_capacity(8192),
            out: Vec::with_capacity(512),
        })
    }

    /// Polls the non-blocking socket until one whole frame is in `buf`.
    fn read_frame_polling(&mut self) -> std::io::Result<()> {
        self.buf.clear();
        let mut need = 4usize;
        let mut have_len = false;
        let mut chunk = [0u8; 4096];
        let mut backoff = Backoff::default();
        loop {
            if !have_len && self.buf.len() >= 4 {
                let n = u32::from_le_bytes([self.buf[0], self.buf[1], self.buf[2], self.buf[3]])
                    as usize;
                if n > MAX_FRAME {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!("frame of {n} bytes exceeds {MAX_FRAME}"),
                    ));
                }
                need = 4 + n;
                have_len = true;
            }
            if have_len && self.buf.len() >= need {
                self.buf.drain(..4);
                return Ok(());
            }
            let want = if have_len { need - self.buf.len() } else { 4 };
            let want = want.max(1).min(chunk.len());
            match self.stream.read(&mut chunk[..want]) {
                Ok(0) => return Err(std::io::ErrorKind::UnexpectedEof.into()),
                Ok(n) => {
                    self.buf.extend_from_slice(&chunk[..n]);
                    backoff.reset();
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => backoff.snooze(),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// Sends one request and waits for its reply.
    pub fn query(&mut self, request: &QueryRequest) -> Result<UdsReply, UdsError> {
        let path = self.path.clone();
        let io = |source| UdsError::Io {
            path: path.clone(),
            source,
        };
        let bytes =
            bincode::serde::encode_to_vec(request, config()).map_err(|e| UdsError::Frame {
                path: path.clone(),
                reason: e.to_string(),
            })?;
        if self.wait == UdsWait::BusyPoll {
            write_all_nonblocking(&mut self.stream, &bytes, &mut self.out).map_err(io)?;
            self.read_frame_polling().map_err(io)?;
        } else {
            write_frame(&mut self.stream, &bytes, &mut self.out).map_err(io)?;
            if !read_frame(&mut self.stream, &mut self.buf).map_err(io)? {
                return Err(UdsError::Frame {
                    path,
                    reason: "server closed the connection".into(),
                });
            }
        }
        bincode::serde::decode_from_slice(&self.buf, config())
            .map(|(r, _)| r)
            .map_err(|e| UdsError::Frame {
                path: self.path.clone(),
                reason: e.to_string(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::{bench_requests, synthetic_input};
    use graspdb_schema::ipc::{RequestError, NAME_LEN};

    /// The socket carries what `answer` writes to shared memory, in both disciplines, and a
    /// name too long for the shared-memory field is refused as there, with the id echoed.
    #[test]
    fn socket_replies_are_the_shared_memory_answer() {
        let index = Arc::new(GraspIndex::build(synthetic_input(2, 50, 1)).unwrap());
        let dir = tempfile::tempdir().unwrap();
        for wait in [UdsWait::Blocking, UdsWait::BusyPoll] {
            let server = UdsServer::start_with(&dir.path().join("s"), index.clone(), wait).unwrap();
            let mut client = UdsClient::connect_with(server.path(), wait).unwrap();
            for req in bench_requests(&index) {
                let mut want = QueryReply::empty(0, Status::Ok);
                answer(Some(&index), &req, &mut want);
                let got = client.query(&req).unwrap();
                assert_eq!(got, UdsReply::from_reply(&want), "{wait}");
                assert_eq!(got.grasps.len(), want.count as usize);
                assert!(!got.grasps.is_empty());
            }
            let mut bad = bench_requests(&index)[0];
            bad.request_id = 77;
            bad.object = [b'o'; NAME_LEN];
            let got = client.query(&bad).unwrap();
            assert_eq!(
                (got.request_id, got.status, got.detail),
                (
                    77,
                    Status::BadRequest as u32,
                    RequestError::ObjectName.code()
                )
            );
        }
    }
}
