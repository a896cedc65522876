//! A client of the monitor's page server, for the `monitor_*` tests: a plain HTTP GET, and
//! the page's WebSocket with tungstenite (the library the server uses, from the other side).

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use tokio_tungstenite::tungstenite::{self, Message, WebSocket};

/// The status line and body of `GET path`.
pub fn http_get(address: &str, path: &str) -> (String, String) {
    let mut stream = TcpStream::connect(address).expect("connect");
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    write!(stream, "GET {path} HTTP/1.1\r\nHost: {address}\r\n\r\n").unwrap();
    let mut reply = String::new();
    stream.read_to_string(&mut reply).expect("reply");
    let (head, body) = reply.split_once("\r\n\r\n").expect("a head and a body");
    (
        head.lines().next().unwrap_or_default().to_owned(),
        body.to_owned(),
    )
}

/// A connected WebSocket of the page.
pub fn connect(address: &str) -> WebSocket<TcpStream> {
    handshake(address, TcpStream::connect(address).expect("connect"))
}

/// The page's WebSocket over a connected `stream`, reads timing out after 5 s.
fn handshake(address: &str, stream: TcpStream) -> WebSocket<TcpStream> {
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .unwrap();
    let (socket, _) =
        tungstenite::client(format!("ws://{address}/ws"), stream).expect("WebSocket handshake");
    socket
}

/// A connected WebSocket whose kernel receive buffer is held at its minimum (set before
/// connecting, so the TCP window is small from the start): a client that stops reading then
/// blocks the server within seconds, instead of after the megabytes loopback auto-tunes to.
pub fn connect_with_small_receive_buffer(address: &str) -> WebSocket<TcpStream> {
    use std::os::fd::FromRawFd;
    let target: std::net::SocketAddrV4 = address.parse().expect("an IPv4 HOST:PORT");
    // SAFETY: a new socket of this process, options and address given as C structs that
    // outlive each call, and the descriptor handed to TcpStream, which closes it.
    let stream = unsafe {
        let fd = libc::socket(libc::AF_INET, libc::SOCK_STREAM, 0);
        assert!(fd >= 0, "socket: {}", std::io::Error::last_os_error());
        let size: libc::c_int = 4096;
        libc::setsockopt(
            fd,
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&size as *const libc::c_int).cast(),
            core::mem::size_of::<libc::c_int>() as libc::socklen_t,
        );
        let sockaddr = libc::sockaddr_in {
            sin_family: libc::AF_INET as libc::sa_family_t,
            sin_port: target.port().to_be(),
            sin_addr: libc::in_addr {
                s_addr: u32::from(*target.ip()).to_be(),
            },
            sin_zero: [0; 8],
        };
        let rc = libc::connect(
            fd,
            (&sockaddr as *const libc::sockaddr_in).cast(),
            core::mem::size_of::<libc::sockaddr_in>() as libc::socklen_t,
        );
        assert_eq!(rc, 0, "connect: {}", std::io::Error::last_os_error());
        TcpStream::from_raw_fd(fd)
    };
    handshake(address, stream)
}

/// Reads JSON messages for `duration` (or until the server closes); returns them.
pub fn read_for(socket: &mut WebSocket<TcpStream>, duration: Duration) -> Vec<serde_json::Value> {
    let end = Instant::now() + duration;
    let mut messages = Vec::new();
    while Instant::now() < end {
        match socket.read() {
            Ok(Message::Text(text)) => {
                messages.push(serde_json::from_str(&text).expect("JSON message"))
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    messages
}

/// The messages of type `kind`.
pub fn of_type<'a>(
    messages: &'a [serde_json::Value],
    kind: &'a str,
) -> impl Iterator<Item = &'a serde_json::Value> + 'a {
    messages.iter().filter(move |m| m["type"] == kind)
}
