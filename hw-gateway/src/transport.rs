//! Byte transports with deadlines: a TCP stream or a serial device (a real port or
//! the pseudo-terminal of the board emulator), both non-blocking and driven by
//! `poll(2)`, so no read or write ever waits past the deadline it is given.

use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::termios::{self, SetArg};
use std::fs::{File, OpenOptions};
use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::os::fd::{AsFd, BorrowedFd};
use std::os::unix::fs::OpenOptionsExt;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// The board emulator's default TCP address, and so the gateway's default `link`.
pub const DEFAULT_TCP: &str = "127.0.0.1:5555";

/// Where the boards are: `host:port` (TCP) or a device path, optionally
/// `path@baud` for a real serial port (a pty needs no baud rate).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Endpoint {
    Tcp(String),
    Serial { path: PathBuf, baud: Option<u32> },
}

impl Endpoint {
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
        _ if e.raw_os_error() == Some(nix::libc::EIO) => TransportError::Closed(e.to_string()),
        _ => TransportError::Io(e),
    }
}

enum Stream {
    Tcp(TcpStream),
    Serial(File),
}

/// An open, non-blocking byte stream.
pub struct Transport {
    stream: Stream,
}

/// Milliseconds until `deadline`, rounded up, for `poll(2)`.
fn poll_timeout(deadline: Instant) -> Option<PollTimeout> {
    let left = deadline.checked_duration_since(Instant::now())?;
    if left.is_zero() {
        return None;
    }
    let ms = left.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    PollTimeout::try_from(ms).ok()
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
    pub fn from_file(f: File) -> io::Result<Self> {
        set_nonblocking(f.as_fd())?;
        Ok(Self {
            stream: Stream::Serial(f),
        })
    }

    fn fd(&self) -> BorrowedFd<'_> {
        match &self.stream {
            Stream::Tcp(s) => s.as_fd(),
            Stream::Serial(f) => f.as_fd(),
        }
    }

    fn wait(&self, flags: PollFlags, deadline: Instant) -> Result<(), TransportError> {
        loop {
            let Some(timeout) = poll_timeout(deadline) else {
                return Err(TransportError::Timeout);
            };
            let mut fds = [PollFd::new(self.fd(), flags)];
            match poll(&mut fds, timeout) {
                Ok(0) => continue, // rounding: re-check the deadline
                Ok(_) => return Ok(()),
                Err(nix::errno::Errno::EINTR) => continue,
                Err(e) => return Err(TransportError::Io(e.into())),
            }
        }
    }

    /// Writes all of `bytes` before `deadline`.
    pub fn write_all(&mut self, mut bytes: &[u8], deadline: Instant) -> Result<(), TransportError> {
        while !bytes.is_empty() {
            let r = match &mut self.stream {
                Stream::Tcp(s) => s.write(bytes),
                Stream::Serial(f) => f.write(bytes),
            };
            match r {
                Ok(0) => return Err(TransportError::Closed("write returned 0".into())),
                Ok(n) => bytes = bytes.get(n..).unwrap_or_default(),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    self.wait(PollFlags::POLLOUT, deadline)?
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
            Stream::Serial(f) => f.write(bytes),
        };
    }

    /// Reads at least one byte into `buf` before `deadline`.
    pub fn read(&mut self, buf: &mut [u8], deadline: Instant) -> Result<usize, TransportError> {
        loop {
            let r = match &mut self.stream {
                Stream::Tcp(s) => s.read(buf),
                Stream::Serial(f) => f.read(buf),
            };
            match r {
                Ok(0) => return Err(TransportError::Closed("end of stream".into())),
                Ok(n) => return Ok(n),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    self.wait(PollFlags::POLLIN, deadline)?
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(classify(e)),
            }
        }
    }
}

fn set_nonblocking(fd: BorrowedFd<'_>) -> io::Result<()> {
    use nix::fcntl::{fcntl, FcntlArg, OFlag};
    let flags = fcntl(fd, FcntlArg::F_GETFL).map_err(io::Error::from)?;
    let flags = OFlag::from_bits_retain(flags) | OFlag::O_NONBLOCK;
    fcntl(fd, FcntlArg::F_SETFL(flags)).map_err(io::Error::from)?;
    Ok(())
}

/// Raw 8-bit mode (no echo, no line editing, no CR/LF mapping, no flow control);
/// a no-op for something that is not a terminal.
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

    #[test]
    fn read_times_out_on_a_silent_peer_and_sees_eof() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap().to_string();
        let mut t = Transport::open(
            &Endpoint::Tcp(addr),
            Instant::now() + Duration::from_secs(1),
        )
        .unwrap();
        let (peer, _) = listener.accept().unwrap();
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
}
