//! Byte transports with deadlines: a TCP stream or a serial device (a real port or
//! the pseudo-terminal of the board emulator), both non-blocking and driven by
//! `poll(2)`, so no read or write ever waits past the deadline it is given.
//!
//! Serial devices and `poll(2)` are unix-only (`cfg(unix)`, through `nix`). On other
//! hosts the link is TCP only, non-blocking, and waits by short sleeps up to the
//! deadline; a serial endpoint is refused when the link opens.

#[cfg(unix)]
use nix::poll::{PollFd, PollFlags};
#[cfg(unix)]
use nix::sys::termios::{self, SetArg};
#[cfg(unix)]
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
#[cfg(unix)]
use std::os::fd::{AsFd, BorrowedFd};
#[cfg(unix)]
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The board emulator's default TCP address, and so the gateway's default `link`.
pub const DEFAULT_TCP: &str = "127.0.0.1:5555";

/// Where the boards are: `host:port` (TCP) or a device path, optionally
/// `path@baud` for a real serial port (a pty needs no baud rate).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    /// TCP, `host:port`
    Tcp(String),
    /// a serial device, `path` or `path@baud`
    Serial {
        /// the device
        path: PathBuf,
        /// the baud rate to set (a pty needs none)
        baud: Option<u32>,
    },
}

impl Endpoint {
    /// Parses `host:port`, `/dev/...` or `/dev/...@baud`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.is_empty() {
            return Err("the link parameter is empty: give host:port (TCP) or a serial device path such as /dev/pts/3".into());
        }
        if s.starts_with('/') || s.starts_with('.') {
            return Ok(match s.rsplit_once('@') {
                Some((path, baud)) => Self::Serial {
                    path: path.into(),
                    baud: Some(baud.parse().map_err(|_| {
                        format!("link \"{s}\": the baud rate after '@' must be an integer")
                    })?),
                },
                None => Self::Serial {
                    path: s.into(),
                    baud: None,
                },
            });
        }
        match s.rsplit_once(':') {
            Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
                Ok(Self::Tcp(s.to_owned()))
            }
            _ => Err(format!(
                "link \"{s}\" is neither host:port nor a device path (starting with '/')"
            )),
        }
    }
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Tcp(a) => write!(f, "tcp {a}"),
            Self::Serial { path, baud: None } => write!(f, "serial {}", path.display()),
            Self::Serial {
                path,
                baud: Some(b),
            } => write!(f, "serial {} at {b} baud", path.display()),
        }
    }
}

/// Why a transport operation failed.
#[derive(Debug)]
pub enum TransportError {
    /// the deadline passed first
    Timeout,
    /// the other end closed the link (EOF, hang-up, reset)
    Closed(String),
    /// any other I/O error
    Io(io::Error),
}

impl std::fmt::Display for TransportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Timeout => write!(f, "timed out"),
            Self::Closed(why) => write!(f, "link closed by the other end ({why})"),
            Self::Io(e) => write!(f, "I/O error: {e}"),
        }
    }
}

fn classify(e: io::Error) -> TransportError {
    use io::ErrorKind::*;
    match e.kind() {
        ConnectionReset | ConnectionAborted | BrokenPipe | UnexpectedEof | NotConnected => {
            TransportError::Closed(e.to_string())
        }
        // a pty whose other side is gone reads EIO
        #[cfg(unix)]
        _ if e.raw_os_error() == Some(nix::libc::EIO) => TransportError::Closed(e.to_string()),
        _ => TransportError::Io(e),
    }
}

enum Stream {
    Tcp(TcpStream),
    #[cfg(unix)]
    Serial(File),
}

/// What a blocked read or write waits for.
#[derive(Clone, Copy)]
enum Ready {
    Read,
    Write,
}

/// An open, non-blocking byte stream.
pub struct Transport {
    stream: Stream,
}

/// How long until `deadline`; `None` once it has come.
fn time_left(deadline: Instant) -> Option<Duration> {
    deadline
        .checked_duration_since(Instant::now())
        .filter(|d| !d.is_zero())
}

/// Waits until `fd` is ready for `flags` or `deadline` passes (`Ok(false)`).
/// `ppoll(2)` where there is one: its timeout has nanosecond resolution, where
/// `poll(2)`'s milliseconds would oversleep a deadline 250 µs away by up to 1 ms.
#[cfg(any(target_os = "linux", target_os = "android", target_os = "freebsd"))]
fn poll_until(fd: BorrowedFd<'_>, flags: PollFlags, deadline: Instant) -> nix::Result<bool> {
    let Some(left) = time_left(deadline) else {
        return Ok(false);
    };
    let mut fds = [PollFd::new(fd, flags)];
    let n = nix::poll::ppoll(&mut fds, Some(nix::sys::time::TimeSpec::from(left)), None)?;
    Ok(n > 0 || Instant::now() < deadline)
}

/// Waits until `fd` is ready for `flags` or `deadline` passes (`Ok(false)`):
/// `poll(2)`, its timeout rounded up to whole milliseconds.
#[cfg(all(
    unix,
    not(any(target_os = "linux", target_os = "android", target_os = "freebsd"))
))]
fn poll_until(fd: BorrowedFd<'_>, flags: PollFlags, deadline: Instant) -> nix::Result<bool> {
    use nix::poll::{poll, PollTimeout};
    let Some(left) = time_left(deadline) else {
        return Ok(false);
    };
    let ms = left.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    let mut fds = [PollFd::new(fd, flags)];
    let n = poll(
        &mut fds,
        PollTimeout::try_from(ms).unwrap_or(PollTimeout::MAX),
    )?;
    Ok(n > 0 || Instant::now() < deadline)
}

impl Transport {
    /// Connects (TCP) or opens and switches to raw mode (serial), within `deadline`.
    pub fn open(endpoint: &Endpoint, deadline: Instant) -> Result<Self, String> {
        let left = deadline
            .checked_duration_since(Instant::now())
            .unwrap_or(Duration::from_millis(1))
            .max(Duration::from_millis(1));
        match endpoint {
            Endpoint::Tcp(addr) => {
                let addrs: Vec<_> = addr
                    .to_socket_addrs()
                    .map_err(|e| format!("cannot resolve {addr}: {e}"))?
                    .collect();
                let mut last = format!("{addr} resolves to no address");
                for a in addrs {
                    match TcpStream::connect_timeout(&a, left) {
                        Ok(s) => {
                            s.set_nodelay(true).map_err(|e| e.to_string())?;
                            s.set_nonblocking(true).map_err(|e| e.to_string())?;
                            return Ok(Self {
                                stream: Stream::Tcp(s),
                            });
                        }
                        Err(e) => last = format!("cannot connect to {a}: {e}"),
                    }
                }
                Err(last)
            }
            #[cfg(not(unix))]
            Endpoint::Serial { path, .. } => Err(format!(
                "cannot open {}: serial devices are supported on unix hosts only; use host:port",
                path.display()
            )),
            #[cfg(unix)]
            Endpoint::Serial { path, baud } => {
                let file = OpenOptions::new()
                    .read(true)
                    .write(true)
                    .custom_flags(nix::libc::O_NOCTTY | nix::libc::O_NONBLOCK)
                    .open(path)
                    .map_err(|e| format!("cannot open {}: {e}", path.display()))?;
                make_raw(file.as_fd(), *baud)
                    .map_err(|e| format!("cannot set {} to raw mode: {e}", path.display()))?;
                Ok(Self {
                    stream: Stream::Serial(file),
                })
            }
        }
    }

    /// Wraps an accepted TCP stream (board emulator side).
    pub fn from_tcp(s: TcpStream) -> io::Result<Self> {
        s.set_nodelay(true)?;
        s.set_nonblocking(true)?;
        Ok(Self {
            stream: Stream::Tcp(s),
        })
    }

    /// Wraps an open device (board emulator side: the pty master).
    #[cfg(unix)]
    pub fn from_file(f: File) -> io::Result<Self> {
        set_nonblocking(f.as_fd())?;
        Ok(Self {
            stream: Stream::Serial(f),
        })
    }

    #[cfg(unix)]
    fn fd(&self) -> BorrowedFd<'_> {
        match &self.stream {
            Stream::Tcp(s) => s.as_fd(),
            Stream::Serial(f) => f.as_fd(),
        }
    }

    #[cfg(unix)]
    fn wait(&self, ready: Ready, deadline: Instant) -> Result<(), TransportError> {
        let flags = match ready {
            Ready::Read => PollFlags::POLLIN,
            Ready::Write => PollFlags::POLLOUT,
        };
        loop {
            // `Ok(true)` may be a wake-up before the deadline with nothing ready
            // (rounding): the caller's read finds out and waits again
            match poll_until(self.fd(), flags, deadline) {
                Ok(true) => return Ok(()),
                Ok(false) => return Err(TransportError::Timeout),
                Err(nix::errno::Errno::EINTR) => continue,
                Err(e) => return Err(TransportError::Io(e.into())),
            }
        }
    }

    /// Without `poll(2)`: a short sleep, the caller retries; the deadline still holds.
    #[cfg(not(unix))]
    fn wait(&self, _ready: Ready, deadline: Instant) -> Result<(), TransportError> {
        let left = time_left(deadline).ok_or(TransportError::Timeout)?;
        std::thread::sleep(left.min(Duration::from_micros(100)));
        Ok(())
    }

    /// Writes all of `bytes` before `deadline`.
    pub fn write_all(&mut self, mut bytes: &[u8], deadline: Instant) -> Result<(), TransportError> {
        while !bytes.is_empty() {
            let r = match &mut self.stream {
                Stream::Tcp(s) => s.write(bytes),
                #[cfg(unix)]
                Stream::Serial(f) => f.write(bytes),
            };
            match r {
                Ok(0) => return Err(TransportError::Closed("write returned 0".into())),
                Ok(n) => bytes = bytes.get(n..).unwrap_or_default(),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    self.wait(Ready::Write, deadline)?
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(classify(e)),
            }
        }
        Ok(())
    }

    /// Writes what fits now, never waiting (for a last frame on the way out).
    pub fn write_now(&mut self, bytes: &[u8]) {
        let _ = match &mut self.stream {
            Stream::Tcp(s) => s.write(bytes),
            #[cfg(unix)]
            Stream::Serial(f) => f.write(bytes),
        };
    }

    /// Reads at least one byte into `buf` before `deadline`.
    pub fn read(&mut self, buf: &mut [u8], deadline: Instant) -> Result<usize, TransportError> {
        self.read_spinning(buf, None, deadline)
    }

    /// As [`Self::read`], but while no byte has come, keeps trying without sleeping
    /// until `spin_until` (if given), and only then blocks in `poll(2)`. A thread that
    /// sleeps in `poll` wakes some time after the bytes arrive (tens of µs on a bare
    /// machine, up to milliseconds on an idle virtual CPU); one that spins sees them
    /// at once. The spin is bounded by `spin_until` and by `deadline`.
    pub fn read_spinning(
        &mut self,
        buf: &mut [u8],
        spin_until: Option<Instant>,
        deadline: Instant,
    ) -> Result<usize, TransportError> {
        let spin_until = spin_until.map(|s| s.min(deadline));
        loop {
            let r = match &mut self.stream {
                Stream::Tcp(s) => s.read(buf),
                #[cfg(unix)]
                Stream::Serial(f) => f.read(buf),
            };
            match r {
                Ok(0) => return Err(TransportError::Closed("end of stream".into())),
                Ok(n) => return Ok(n),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    if spin_until.is_some_and(|s| Instant::now() < s) {
                        std::hint::spin_loop();
                    } else {
                        self.wait(Ready::Read, deadline)?
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(classify(e)),
            }
        }
    }
}

#[cfg(unix)]
fn set_nonblocking(fd: BorrowedFd<'_>) -> io::Result<()> {
    use nix::fcntl::{fcntl, FcntlArg, OFlag};
    let flags = fcntl(fd, FcntlArg::F_GETFL).map_err(io::Error::from)?;
    let flags = OFlag::from_bits_retain(flags) | OFlag::O_NONBLOCK;
    fcntl(fd, FcntlArg::F_SETFL(flags)).map_err(io::Error::from)?;
    Ok(())
}

/// Raw 8-bit mode (no echo, no line editing, no CR/LF mapping, no flow control);
/// a no-op for something that is not a terminal.
#[cfg(unix)]
pub fn make_raw(fd: BorrowedFd<'_>, baud: Option<u32>) -> io::Result<()> {
    if !nix::unistd::isatty(fd).unwrap_or(false) {
        return Ok(());
    }
    let mut t = termios::tcgetattr(fd).map_err(io::Error::from)?;
    termios::cfmakeraw(&mut t);
    if let Some(b) = baud {
        let rate = baud_rate(b).ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("{b} is not a standard baud rate"),
            )
        })?;
        termios::cfsetspeed(&mut t, rate).map_err(io::Error::from)?;
    }
    termios::tcsetattr(fd, SetArg::TCSANOW, &t).map_err(io::Error::from)?;
    Ok(())
}

#[cfg(unix)]
fn baud_rate(b: u32) -> Option<termios::BaudRate> {
    use termios::BaudRate::*;
    Some(match b {
        9600 => B9600,
        19200 => B19200,
        38400 => B38400,
        57600 => B57600,
        115200 => B115200,
        230400 => B230400,
        460800 => B460800,
        500000 => B500000,
        921600 => B921600,
        1000000 => B1000000,
        2000000 => B2000000,
        3000000 => B3000000,
        4000000 => B4000000,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_parse() {
        assert_eq!(
            Endpoint::parse("127.0.0.1:5555").unwrap(),
            Endpoint::Tcp("127.0.0.1:5555".into())
        );
        assert_eq!(
            Endpoint::parse("localhost:1").unwrap(),
            Endpoint::Tcp("localhost:1".into())
        );
        assert_eq!(
            Endpoint::parse("/dev/pts/3").unwrap(),
            Endpoint::Serial {
                path: "/dev/pts/3".into(),
                baud: None
            }
        );
        assert_eq!(
            Endpoint::parse("/dev/ttyUSB0@921600").unwrap(),
            Endpoint::Serial {
                path: "/dev/ttyUSB0".into(),
                baud: Some(921600)
            }
        );
        assert!(Endpoint::parse("").is_err());
        assert!(Endpoint::parse("nohost").is_err());
        assert!(Endpoint::parse("host:99999").is_err());
        assert!(Endpoint::parse("/dev/x@fast").is_err());
    }

    /// A transport connected over loopback TCP, and its peer's end.
    fn connected() -> (Transport, std::net::TcpStream) {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap().to_string();
        let t = Transport::open(
            &Endpoint::Tcp(addr),
            Instant::now() + Duration::from_secs(1),
        )
        .unwrap();
        (t, listener.accept().unwrap().0)
    }

    #[test]
    fn read_times_out_on_a_silent_peer_and_sees_eof() {
        let (mut t, peer) = connected();
        let start = Instant::now();
        let mut buf = [0u8; 8];
        let r = t.read(&mut buf, start + Duration::from_millis(30));
        assert!(matches!(r, Err(TransportError::Timeout)), "{r:?}");
        let took = start.elapsed();
        assert!(
            took >= Duration::from_millis(30) && took < Duration::from_millis(200),
            "{took:?}"
        );
        drop(peer);
        let r = t.read(&mut buf, Instant::now() + Duration::from_secs(1));
        assert!(matches!(r, Err(TransportError::Closed(_))), "{r:?}");
    }

    /// The spin ends at the deadline even when asked to go on past it, and bytes
    /// that come while it spins are read.
    #[test]
    fn a_spinning_read_keeps_its_deadline_and_sees_bytes() {
        let (mut t, mut peer) = connected();
        let start = Instant::now();
        let mut buf = [0u8; 8];
        let spin = Some(start + Duration::from_secs(10));
        let r = t.read_spinning(&mut buf, spin, start + Duration::from_millis(20));
        assert!(matches!(r, Err(TransportError::Timeout)), "{r:?}");
        let took = start.elapsed();
        assert!(
            took >= Duration::from_millis(20) && took < Duration::from_millis(200),
            "{took:?}"
        );
        let writer = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(5));
            peer.write_all(b"ab").unwrap();
            peer
        });
        let now = Instant::now();
        let n = t
            .read_spinning(
                &mut buf,
                Some(now + Duration::from_secs(1)),
                now + Duration::from_secs(2),
            )
            .unwrap();
        assert_eq!(&buf[..n], b"ab"[..n].as_ref());
        drop(writer.join().unwrap());
    }
}
