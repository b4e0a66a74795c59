//! The OS services only the KUKA bridge needs: SIGUSR1 as the tare command, what the
//! kernel has queued on the RSI socket, whether a UDP port is bound. (The clock and
//! SCHED_FIFO are [`crate::rt`]'s, shared with the daemon: the daemon stamps its setpoints
//! with the same `CLOCK_MONOTONIC`.)
//! They need `unsafe` (libc calls without a safe wrapper in our dependencies); each block
//! states why it is sound.
#![allow(unsafe_code)]

static TARE_REQUESTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

extern "C" fn on_sigusr1(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    TARE_REQUESTED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Makes SIGUSR1 request a tare; returns the flag it sets (the bridge clears it when taken).
pub fn tare_on_sigusr1() -> Result<&'static std::sync::atomic::AtomicBool, std::io::Error> {
    let handler = on_sigusr1 as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: the handler only performs an atomic store (async-signal-safe) and is a valid
    // `extern "C" fn(c_int)` for the whole program's life.
    let old = unsafe { libc::signal(libc::SIGUSR1, handler) };
    if old == libc::SIG_ERR { Err(std::io::Error::last_os_error()) } else { Ok(&TARE_REQUESTED) }
}

/// The address of the next datagram queued on `socket`, without taking it off the queue
/// (`None`: nothing is queued). The RSI loop answers only the newest of the KRC's datagrams:
/// a reply to an older one, already overtaken, would reach the KRC after its cycle with a
/// stale IPOC.
pub fn queued_sender(socket: &std::net::UdpSocket) -> Option<std::net::IpAddr> {
    use std::os::fd::AsRawFd;
    let mut storage: libc::sockaddr_storage = unsafe_zeroed_storage();
    let mut len = size_of::<libc::sockaddr_storage>() as libc::socklen_t;
    let mut byte = 0u8;
    // SAFETY: the fd is the socket's, open for the call; `byte` is a writable 1-byte buffer,
    // `storage`/`len` a writable address buffer of the length given. MSG_PEEK leaves the
    // datagram queued, MSG_DONTWAIT returns at once.
    let rc = unsafe {
        libc::recvfrom(
            socket.as_raw_fd(),
            (&raw mut byte).cast(),
            1,
            libc::MSG_PEEK | libc::MSG_DONTWAIT,
            (&raw mut storage).cast(),
            &mut len,
        )
    };
    if rc < 0 {
        return None;
    }
    match storage.ss_family as libc::c_int {
        libc::AF_INET => {
            // SAFETY: the kernel wrote a `sockaddr_in` (family AF_INET), which fits in and is
            // no more aligned than `sockaddr_storage`.
            let a = unsafe { &*(&raw const storage).cast::<libc::sockaddr_in>() };
            Some(std::net::Ipv4Addr::from(u32::from_be(a.sin_addr.s_addr)).into())
        }
        libc::AF_INET6 => {
            // SAFETY: as above, for AF_INET6 and `sockaddr_in6`.
            let a = unsafe { &*(&raw const storage).cast::<libc::sockaddr_in6>() };
            Some(std::net::Ipv6Addr::from(a.sin6_addr.s6_addr).into())
        }
        _ => None,
    }
}

fn unsafe_zeroed_storage() -> libc::sockaddr_storage {
    // SAFETY: `sockaddr_storage` is plain old data; all-zero bytes are a valid value.
    unsafe { core::mem::zeroed() }
}

/// Whether some process listens on UDP `addr` (IPv4), read from `/proc/net/udp`: nothing is
/// sent or bound, so asking cannot disturb the bridge that is starting. Those who start a
/// bridge (the demo, the tests) wait on it in the commissioning order: bridge, then RSI_ON.
pub fn udp_listening(addr: std::net::SocketAddr) -> bool {
    let std::net::IpAddr::V4(ip) = addr.ip() else { return false };
    // The table writes the address as the u32 in host byte order, in hex, then the port.
    let want = format!("{:08X}:{:04X}", u32::from_ne_bytes(ip.octets()), addr.port());
    std::fs::read_to_string("/proc/net/udp")
        .is_ok_and(|t| t.lines().skip(1).any(|l| l.split_whitespace().nth(1) == Some(want.as_str())))
}
