//! The Foxglove WebSocket protocol under both of its names. The `foxglove` crate's server
//! accepts only the subprotocol's new name, `foxglove.sdk.v1` (v1.1); Lichtblick, older Foxglove
//! releases and `@foxglove/ws-protocol`'s client offer `foxglove.websocket.v1`, the same protocol
//! under its first name, and are refused. This front door listens on the public address and
//! hands every connection to the crate's server (on a loopback port of its own), renaming the
//! subprotocol in the HTTP upgrade handshake — the request's offer, then the answer back — and
//! copying the WebSocket bytes both ways untouched after it.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The protocol's first name, which the crate refuses.
const OLD_NAME: &str = "foxglove.websocket.v1";
/// The name the crate speaks it under.
const NEW_NAME: &str = "foxglove.sdk.v1";
/// A handshake larger than this is not a browser's or a client library's: refused.
const MAX_HANDSHAKE: usize = 16 * 1024;

/// The front door: its accept thread stops when this is dropped.
pub(crate) struct Shim {
    port: u16,
    stop: Arc<AtomicBool>,
}

impl Shim {
    /// Listens on `public` and passes connections to `inner` (the crate's server).
    pub(crate) fn start(public: SocketAddr, inner: SocketAddr) -> std::io::Result<Shim> {
        let listener = TcpListener::bind(public)?;
        let port = listener.local_addr()?.port();
        // Non-blocking, so the accept loop sees the stop flag.
        listener.set_nonblocking(true)?;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        std::thread::Builder::new().name("foxglove-shim".into()).spawn(move || {
            while !flag.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((client, _)) => {
                        let _ = std::thread::Builder::new().name("foxglove-conn".into()).spawn(move || {
                            let _ = serve(client, inner);
                        });
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(20));
                    }
                    Err(_) => std::thread::sleep(Duration::from_millis(20)),
                }
            }
        })?;
        Ok(Shim { port, stop })
    }

    /// The public port.
    pub(crate) fn port(&self) -> u16 {
        self.port
    }
}

impl Drop for Shim {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Reads an HTTP head (up to and including the blank line); returns it and any bytes after it.
fn read_head(stream: &mut TcpStream) -> std::io::Result<(String, Vec<u8>)> {
    let mut buffer = Vec::with_capacity(1024);
    let mut chunk = [0u8; 2048];
    loop {
        if let Some(end) = buffer.windows(4).position(|w| w == b"\r\n\r\n") {
            let rest = buffer.split_off(end + 4);
            let head = String::from_utf8(buffer)
                .map_err(|_| std::io::Error::new(std::io::ErrorKind::InvalidData, "the handshake is not UTF-8"))?;
            return Ok((head, rest));
        }
        if buffer.len() > MAX_HANDSHAKE {
            return Err(std::io::Error::new(std::io::ErrorKind::InvalidData, "the handshake is too long"));
        }
        let n = stream.read(&mut chunk)?;
        if n == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        buffer.extend_from_slice(&chunk[..n]);
    }
}

/// `head` with the value of its `Sec-WebSocket-Protocol` header passed through `rename`.
fn rename_protocol(head: &str, rename: impl Fn(&str) -> Option<String>) -> (String, bool) {
    let mut renamed = false;
    let lines: Vec<String> = head
        .split("\r\n")
        .map(|line| match line.split_once(':') {
            Some((name, value)) if name.trim().eq_ignore_ascii_case("sec-websocket-protocol") => {
                match rename(value.trim()) {
                    Some(new) => {
                        renamed = true;
                        format!("{}: {new}", name.trim())
                    }
                    None => line.to_string(),
                }
            }
            _ => line.to_string(),
        })
        .collect();
    (lines.join("\r\n"), renamed)
}

/// The client's offer with the old name replaced by the new, when it offers only the old one.
fn request_offer(value: &str) -> Option<String> {
    let offers: Vec<&str> = value.split(',').map(str::trim).collect();
    let speaks_new = offers.iter().any(|o| o.starts_with(NEW_NAME));
    (offers.contains(&OLD_NAME) && !speaks_new)
        .then(|| offers.iter().map(|o| if *o == OLD_NAME { NEW_NAME } else { o }).collect::<Vec<_>>().join(", "))
}

/// One connection: the handshake renamed where the client needs it, then both directions copied.
fn serve(mut client: TcpStream, inner: SocketAddr) -> std::io::Result<()> {
    client.set_nodelay(true)?;
    let (request, early) = read_head(&mut client)?;
    let (request, renamed) = rename_protocol(&request, request_offer);
    let mut server = TcpStream::connect(inner)?;
    server.set_nodelay(true)?;
    server.write_all(request.as_bytes())?;
    server.write_all(&early)?;
    let (response, rest) = read_head(&mut server)?;
    let response = if renamed {
        rename_protocol(&response, |v| (v == NEW_NAME).then(|| OLD_NAME.to_string())).0
    } else {
        response
    };
    client.write_all(response.as_bytes())?;
    client.write_all(&rest)?;
    let (mut client_read, mut server_write) = (client.try_clone()?, server.try_clone()?);
    let upstream = std::thread::Builder::new().name("foxglove-up".into()).spawn(move || {
        let _ = std::io::copy(&mut client_read, &mut server_write);
        let _ = server_write.shutdown(Shutdown::Write);
    })?;
    let _ = std::io::copy(&mut server, &mut client);
    let _ = client.shutdown(Shutdown::Both);
    let _ = upstream.join();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_an_offer_of_the_old_name_alone_is_renamed() {
        assert_eq!(request_offer("foxglove.websocket.v1").as_deref(), Some("foxglove.sdk.v1"));
        assert_eq!(request_offer("foo, foxglove.websocket.v1").as_deref(), Some("foo, foxglove.sdk.v1"));
        assert_eq!(request_offer("foxglove.sdk.v1"), None);
        assert_eq!(request_offer("foxglove.websocket.v1, foxglove.sdk.v1.1"), None);
        assert_eq!(request_offer("chat"), None);
    }

    #[test]
    fn the_header_is_found_in_any_case_and_the_rest_kept() {
        let head =
            "GET / HTTP/1.1\r\nHost: x\r\nsec-websocket-protocol: foxglove.websocket.v1\r\nUpgrade: websocket\r\n\r\n";
        let (out, renamed) = rename_protocol(head, request_offer);
        assert!(renamed);
        assert_eq!(
            out,
            "GET / HTTP/1.1\r\nHost: x\r\nsec-websocket-protocol: foxglove.sdk.v1\r\nUpgrade: websocket\r\n\r\n"
        );
        let (same, renamed) = rename_protocol("GET / HTTP/1.1\r\nHost: x\r\n\r\n", request_offer);
        assert!(!renamed);
        assert_eq!(same, "GET / HTTP/1.1\r\nHost: x\r\n\r\n");
    }
}
