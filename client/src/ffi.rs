//! The C ABI of the client (`clients/c/graspdb_client.h`), built into `libgraspdb_client.so`
//! by this crate's `cdylib` target.
//!
//! Every function returns the reply's protocol status (0..=6, docs/protocol.md) or one of the
//! negative `GRASPDB_E_*` codes below for failures that are not a reply. No panic crosses the
//! boundary: each body runs under `catch_unwind` and a panic becomes [`GRASPDB_E_PANIC`].
//! The request and reply types are `graspdb_schema::ipc`'s, whose layout the header mirrors
//! (a test compiles a C program printing `offsetof` of every field and compares).

use crate::client::{ClientError, ClientOptions, QueryClient};
use crate::wait::WaitMode;
use graspdb_schema::ipc::{self, QueryReply, QueryRequest, NAME_LEN};
use std::ffi::{c_char, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

/// A null pointer, a service or name that is not UTF-8 or does not fit, or an unknown mode.
pub const GRASPDB_E_INVALID_ARGUMENT: i32 = -1;
/// No query server is running on the service.
pub const GRASPDB_E_NO_SERVER: i32 = -2;
/// No reply within the client's timeout.
pub const GRASPDB_E_TIMEOUT: i32 = -3;
/// An iceoryx2 failure (opening the services, a port, a loan or a send).
pub const GRASPDB_E_IPC: i32 = -4;
/// A panic inside the library, caught at the boundary (a bug; please report it).
pub const GRASPDB_E_PANIC: i32 = -5;

/// The opaque client handle of the C ABI.
pub struct GraspdbClient {
    client: QueryClient,
    next_id: u64,
}

fn guard(f: impl FnOnce() -> i32) -> i32 {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(GRASPDB_E_PANIC)
}

fn code_of(e: &ClientError) -> i32 {
    match e {
        ClientError::NoServer(_) => GRASPDB_E_NO_SERVER,
        ClientError::Timeout { .. } => GRASPDB_E_TIMEOUT,
        _ => GRASPDB_E_IPC,
    }
}

/// # Safety
/// `s` is null or points to a NUL-terminated string.
unsafe fn str_arg<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        return None;
    }
    // SAFETY: the caller passes a NUL-terminated string (the header's contract).
    unsafe { CStr::from_ptr(s) }.to_str().ok()
}

/// Opens a client on `service` (NULL = `graspdb/query`) that waits at most `timeout_ms` for
/// each reply, spinning. Succeeds even when no server runs yet.
///
/// # Safety
/// `service` is null or a NUL-terminated string; `out` is null or points to writable storage
/// for one pointer.
#[no_mangle]
pub unsafe extern "C" fn graspdb_client_open(
    service: *const c_char,
    timeout_ms: u32,
    out: *mut *mut GraspdbClient,
) -> i32 {
    // SAFETY: forwarded contract.
    unsafe { graspdb_client_open_with(service, timeout_ms, 0, out) }
}

/// As [`graspdb_client_open`], with a wait mode: 0 spin, 1 block, 2 hybrid.
///
/// # Safety
/// As [`graspdb_client_open`].
#[no_mangle]
pub unsafe extern "C" fn graspdb_client_open_with(
    service: *const c_char,
    timeout_ms: u32,
    wait: u32,
    out: *mut *mut GraspdbClient,
) -> i32 {
    guard(|| {
        if out.is_null() {
            return GRASPDB_E_INVALID_ARGUMENT;
        }
        // SAFETY: `out` is non-null and writable (the contract).
        unsafe { *out = std::ptr::null_mut() };
        let name = if service.is_null() {
            crate::service::DEFAULT_SERVICE
        } else {
            // SAFETY: non-null and NUL-terminated (the contract).
            match unsafe { str_arg(service) } {
                Some(s) => s,
                None => return GRASPDB_E_INVALID_ARGUMENT,
            }
        };
        let wait = match wait {
            0 => WaitMode::Spin,
            1 => WaitMode::Block,
            2 => WaitMode::Hybrid,
            _ => return GRASPDB_E_INVALID_ARGUMENT,
        };
        let options = ClientOptions {
            wait,
            timeout: Duration::from_millis(u64::from(timeout_ms.max(1))),
            ..ClientOptions::default()
        };
        match QueryClient::connect_with(name, options) {
            Ok(client) => {
                let handle = Box::new(GraspdbClient { client, next_id: 1 });
                // SAFETY: as above.
                unsafe { *out = Box::into_raw(handle) };
                0
            }
            Err(ClientError::Service(crate::service::ServiceError::Name { .. })) => {
                GRASPDB_E_INVALID_ARGUMENT
            }
            Err(e) => code_of(&e),
        }
    })
}

/// Sends `request` (its `request_id` is replaced by the client's own counter) and copies the
/// reply into `reply`. Returns the reply's status, or a negative transport code (then `reply`
/// is zeroed).
///
/// # Safety
/// `client` comes from `graspdb_client_open` and is not closed; `request` points to a readable
/// `graspdb_QueryRequest`, `reply` to a writable `graspdb_QueryReply`.
#[no_mangle]
pub unsafe extern "C" fn graspdb_client_query(
    client: *mut GraspdbClient,
    request: *const QueryRequest,
    reply: *mut QueryReply,
) -> i32 {
    guard(|| {
        if client.is_null() || request.is_null() || reply.is_null() {
            return GRASPDB_E_INVALID_ARGUMENT;
        }
        // SAFETY: valid, exclusive and aligned per the contract; every bit pattern of the
        // request is a valid value (plain old data), so reading it is sound.
        let (c, mut req, out) = unsafe { (&mut *client, *request, &mut *reply) };
        *out = QueryReply::empty(0, ipc::Status::Ok);
        out.status = 0;
        req.request_id = c.next_id;
        c.next_id += 1;
        match c.client.query(&req) {
            Ok(view) => {
                *out = *view;
                out.status as i32
            }
            Err(e) => code_of(&e),
        }
    })
}

/// Asks for the description of `hand` (NULL or "" = the server's default hand) and copies the
/// reply into `reply` (`reply->body.hand` on status 0). Returns the status or a negative code.
///
/// # Safety
/// As [`graspdb_client_query`]; `hand` is null or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn graspdb_client_describe_hand(
    client: *mut GraspdbClient,
    hand: *const c_char,
    reply: *mut QueryReply,
) -> i32 {
    guard(|| {
        let name = if hand.is_null() {
            ""
        } else {
            // SAFETY: non-null and NUL-terminated (the contract).
            match unsafe { str_arg(hand) } {
                Some(s) => s,
                None => return GRASPDB_E_INVALID_ARGUMENT,
            }
        };
        let Some(req) = QueryRequest::describe_hand(0, name) else {
            return GRASPDB_E_INVALID_ARGUMENT;
        };
        // SAFETY: forwarded contract; `req` is a live local.
        unsafe { graspdb_client_query(client, &req, reply) }
    })
}

/// Fills `request` with a grasps request for the best `k` grasps of `object`: protocol
/// version, default hand, every preshape, object at the origin, no filter. Returns 0, or
/// `GRASPDB_E_INVALID_ARGUMENT` when a pointer is null or the name does not fit in 63 bytes.
///
/// # Safety
/// `request` points to a writable `graspdb_QueryRequest`; `object` is a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn graspdb_request_init(
    request: *mut QueryRequest,
    object: *const c_char,
    k: u32,
) -> i32 {
    guard(|| {
        if request.is_null() {
            return GRASPDB_E_INVALID_ARGUMENT;
        }
        // SAFETY: NUL-terminated or null (the contract).
        let Some(object) = (unsafe { str_arg(object) }) else {
            return GRASPDB_E_INVALID_ARGUMENT;
        };
        let Some(r) = QueryRequest::new(0, object, k) else {
            return GRASPDB_E_INVALID_ARGUMENT;
        };
        // SAFETY: writable and aligned (the contract).
        unsafe { *request = r };
        0
    })
}

/// Closes a client (NULL is ignored).
///
/// # Safety
/// `client` comes from `graspdb_client_open` and is not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn graspdb_client_close(client: *mut GraspdbClient) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if !client.is_null() {
            // SAFETY: from Box::into_raw in graspdb_client_open, closed once (the contract).
            drop(unsafe { Box::from_raw(client) });
        }
    }));
}

/// The protocol version this library speaks (the `version` of its requests).
#[no_mangle]
pub extern "C" fn graspdb_protocol_version() -> u32 {
    ipc::PROTOCOL_VERSION
}

const _: () = assert!(NAME_LEN == 64);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_pointers_are_invalid_arguments_not_crashes() {
        unsafe {
            assert_eq!(
                graspdb_client_open(std::ptr::null(), 10, std::ptr::null_mut()),
                GRASPDB_E_INVALID_ARGUMENT
            );
            let mut reply = QueryReply::empty(0, ipc::Status::Ok);
            let req = QueryRequest::new(0, "x", 1).unwrap();
            assert_eq!(
                graspdb_client_query(std::ptr::null_mut(), &req, &mut reply),
                GRASPDB_E_INVALID_ARGUMENT
            );
            assert_eq!(
                graspdb_request_init(std::ptr::null_mut(), c"x".as_ptr(), 1),
                GRASPDB_E_INVALID_ARGUMENT
            );
            let mut r = req;
            assert_eq!(graspdb_request_init(&mut r, c"mug".as_ptr(), 5), 0);
            assert_eq!((ipc::read_name(&r.object), r.k), (Some("mug"), 5));
            let long = std::ffi::CString::new("x".repeat(64)).unwrap();
            assert_eq!(
                graspdb_request_init(&mut r, long.as_ptr(), 5),
                GRASPDB_E_INVALID_ARGUMENT
            );
            graspdb_client_close(std::ptr::null_mut());
        }
    }

    #[test]
    fn a_panic_is_a_code() {
        assert_eq!(guard(|| panic!("boom")), GRASPDB_E_PANIC);
    }
}
