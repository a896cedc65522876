//! The page's server: `GET /` and `/monitor.js` (the page, built into the binary) and `/ws`,
//! the WebSocket of [`PageFeed`](super::page_feed::PageFeed) messages. Each client costs a
//! bounded amount: a request head of at most 8 KiB read within 5 s, a capped client count,
//! messages from the client read and dropped (at most 64 KiB each), and a client that falls
//! [`QUEUED_MESSAGES`](super::page_feed::QUEUED_MESSAGES) behind, or whose socket takes more
//! than [`SEND_TIMEOUT`] to take one message, is dropped instead of buffered.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::broadcast;
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;
use tokio_tungstenite::tungstenite::{Message, Utf8Bytes};

const PAGE_HTML: &str = include_str!("page/index.html");
const PAGE_JS: &str = include_str!("page/monitor.js");

/// Clients served at once (pages, scripts and WebSockets together).
const MAX_CLIENTS: usize = 64;
/// Largest request head read; a longer one is refused.
const MAX_REQUEST_HEAD: usize = 8 * 1024;
/// Time a client has to send its request head.
const REQUEST_TIMEOUT: Duration = Duration::from_secs(5);
/// Longest a client's socket may take to accept one message.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(2);
/// Largest message accepted from a client; the page sends none.
const MAX_CLIENT_MESSAGE: usize = 64 * 1024;
/// The kernel's send buffer of a WebSocket client (Linux doubles it). Fixed rather than
/// auto-tuned up to megabytes, so that a client that stops reading fills it within seconds and
/// is dropped, instead of the kernel holding its backlog.
const SEND_BUFFER_BYTES: libc::c_int = 64 * 1024;

/// The feed's sender and its hello, shared by every connection.
#[derive(Clone)]
pub struct Feed {
    pub sender: broadcast::Sender<Utf8Bytes>,
    pub hello: Utf8Bytes,
}

/// Accepts connections until the runtime ends.
pub async fn serve(listener: TcpListener, feed: Feed) {
    let clients = Arc::new(AtomicUsize::new(0));
    loop {
        let Ok((mut stream, _)) = listener.accept().await else {
            // Out of file descriptors, say: wait rather than spin.
            tokio::time::sleep(Duration::from_millis(50)).await;
            continue;
        };
        if clients.fetch_add(1, Ordering::Relaxed) >= MAX_CLIENTS {
            clients.fetch_sub(1, Ordering::Relaxed);
            let _ = tokio::time::timeout(
                SEND_TIMEOUT,
                respond(
                    &mut stream,
                    "503 Service Unavailable",
                    "text/plain",
                    "too many clients\n",
                ),
            )
            .await;
            continue;
        }
        let (feed, clients) = (feed.clone(), clients.clone());
        tokio::spawn(async move {
            let _ = stream.set_nodelay(true);
            serve_one(stream, &feed).await;
            clients.fetch_sub(1, Ordering::Relaxed);
        });
    }
}

async fn serve_one(mut stream: TcpStream, feed: &Feed) {
    let Ok(Some((path, head_len))) =
        tokio::time::timeout(REQUEST_TIMEOUT, peek_request(&stream)).await
    else {
        return;
    };
    if path == "/ws" {
        limit_send_buffer(&stream);
        // tungstenite reads the request itself, from the start.
        stream_feed(stream, feed).await;
        return;
    }
    let mut head = vec![0; head_len];
    if stream.read_exact(&mut head).await.is_err() {
        return;
    }
    let reply = match path.as_str() {
        "/" | "/index.html" => {
            respond(&mut stream, "200 OK", "text/html; charset=utf-8", PAGE_HTML)
        }
        "/monitor.js" => respond(
            &mut stream,
            "200 OK",
            "text/javascript; charset=utf-8",
            PAGE_JS,
        ),
        _ => respond(&mut stream, "404 Not Found", "text/plain", "not found\n"),
    };
    let _ = tokio::time::timeout(SEND_TIMEOUT, reply).await;
}

/// The path of a complete GET request head and the head's length, looked at without taking it
/// off the socket; `None` for anything else (the connection is then closed).
async fn peek_request(stream: &TcpStream) -> Option<(String, usize)> {
    let mut buffer = vec![0; MAX_REQUEST_HEAD];
    loop {
        let n = stream.peek(&mut buffer).await.ok()?;
        if n == 0 {
            return None;
        }
        let mut headers = [httparse::EMPTY_HEADER; 32];
        let mut request = httparse::Request::new(&mut headers);
        match request.parse(&buffer[..n]).ok()? {
            httparse::Status::Complete(head_len) => {
                return (request.method == Some("GET"))
                    .then(|| (request.path.unwrap_or("/").to_owned(), head_len));
            }
            httparse::Status::Partial if n == buffer.len() => return None,
            // Peeking again returns at once with the same bytes: wait for more.
            httparse::Status::Partial => tokio::time::sleep(Duration::from_millis(10)).await,
        }
    }
}

fn limit_send_buffer(stream: &TcpStream) {
    use std::os::fd::AsRawFd;
    // SAFETY: setsockopt on a socket this process owns, with a c_int that outlives the call.
    // A failure leaves the kernel's default: the broadcast's lag still drops the client.
    unsafe {
        libc::setsockopt(
            stream.as_raw_fd(),
            libc::SOL_SOCKET,
            libc::SO_SNDBUF,
            (&SEND_BUFFER_BYTES as *const libc::c_int).cast(),
            core::mem::size_of::<libc::c_int>() as libc::socklen_t,
        );
    }
}

async fn respond(stream: &mut TcpStream, status: &str, content_type: &str, body: &str) {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    );
    if stream.write_all(head.as_bytes()).await.is_ok()
        && stream.write_all(body.as_bytes()).await.is_ok()
    {
        let _ = stream.shutdown().await;
    }
}

/// One WebSocket client: the hello, then every feed message until the client leaves, lags or
/// stalls.
async fn stream_feed(stream: TcpStream, feed: &Feed) {
    let config = WebSocketConfig::default()
        .max_message_size(Some(MAX_CLIENT_MESSAGE))
        .max_frame_size(Some(MAX_CLIENT_MESSAGE))
        .max_write_buffer_size(1 << 20);
    let handshake = tokio_tungstenite::accept_async_with_config(stream, Some(config));
    let Ok(Ok(socket)) = tokio::time::timeout(REQUEST_TIMEOUT, handshake).await else {
        return;
    };
    let mut feed_rx = feed.sender.subscribe();
    let (mut to_client, mut from_client) = socket.split();
    let mut next = Some(feed.hello.clone());
    loop {
        if let Some(text) = next.take() {
            match tokio::time::timeout(SEND_TIMEOUT, to_client.send(Message::Text(text))).await {
                Ok(Ok(())) => {}
                _ => return,
            }
        }
        tokio::select! {
            message = feed_rx.recv() => match message {
                Ok(text) => next = Some(text),
                // Lagged: the client is too slow; dropped, not buffered.
                Err(_) => return,
            },
            incoming = from_client.next() => match incoming {
                // Whatever a client sends (pings are answered by tungstenite) is dropped.
                Some(Ok(_)) => {}
                _ => return,
            },
        }
    }
}
