//! A UDP receiver named on a command line (`host:port`, or `host` for the protocol's own port), and
//! the unbound local socket datagrams go to it from. Shared by the live senders ([`super::vmc`],
//! [`super::live_link`]).

use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};

use crate::error::{GdpError, Result};

/// Where a live sender's datagrams go. Nothing waits for the receiver, which may not be listening.
#[derive(Debug)]
pub struct UdpTarget {
    /// The protocol's name, for errors ("VMC receiver", "Live Link").
    protocol: &'static str,
    socket: UdpSocket,
    target: SocketAddr,
}

impl UdpTarget {
    /// `target` resolved, with `default_port` where it names none.
    pub fn new(protocol: &'static str, target: &str, default_port: u16) -> Result<Self> {
        let bad = |msg: String| GdpError::Udp {
            protocol,
            target: target.to_string(),
            msg,
        };
        let target_addr = with_default_port(target, default_port)
            .map_err(bad)?
            .to_socket_addrs()
            .map_err(|e| bad(format!("not a host:port ({e})")))?
            .next()
            .ok_or_else(|| bad("the host has no address".into()))?;
        let local: SocketAddr = if target_addr.is_ipv4() {
            ([0, 0, 0, 0], 0).into()
        } else {
            (std::net::Ipv6Addr::UNSPECIFIED, 0).into()
        };
        let socket = UdpSocket::bind(local).map_err(|e| bad(format!("no UDP socket: {e}")))?;
        Ok(Self {
            protocol,
            socket,
            target: target_addr,
        })
    }

    pub fn addr(&self) -> SocketAddr {
        self.target
    }

    /// Sends one datagram.
    pub fn send(&self, datagram: &[u8]) -> Result<()> {
        self.socket
            .send_to(datagram, self.target)
            .map(|_| ())
            .map_err(|e| GdpError::Udp {
                protocol: self.protocol,
                target: self.target.to_string(),
                msg: format!("sending a frame: {e}"),
            })
    }
}

/// `target` as `host:port`: as given where it has a port, else with `default_port`.
fn with_default_port(target: &str, default_port: u16) -> std::result::Result<String, String> {
    if target.is_empty() {
        return Err(format!(
            "empty: give host:port, e.g. 127.0.0.1:{default_port}"
        ));
    }
    if target.parse::<SocketAddr>().is_ok() {
        return Ok(target.to_string());
    }
    if let Ok(ip) = target.parse::<std::net::IpAddr>() {
        return Ok(SocketAddr::new(ip, default_port).to_string());
    }
    match target.rsplit_once(':') {
        // (A colon in the host part is an IPv6 address, bracketed when it has a port.)
        Some((host, port)) if !host.contains(':') || host.ends_with(']') => port
            .parse::<u16>()
            .map(|_| target.to_string())
            .map_err(|_| format!("port {port:?} is not a number 0..=65535")),
        Some(_) => Err("an IPv6 address with a port is written [addr]:port".into()),
        None => Ok(format!("{target}:{default_port}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn any_target_text_is_taken_or_refused_without_a_panic(
            // Any text, and text made of what addresses are made of.
            target in prop_oneof!["\\PC{0,40}", "[0-9a-f:.\\[\\]]{0,24}"],
            port in any::<u16>(),
        ) {
            if let Ok(with_port) = with_default_port(&target, port) {
                // What comes back names a port: the one given, or the default.
                let (_, p) = with_port.rsplit_once(':').expect("host:port");
                prop_assert!(p.parse::<u16>().is_ok(), "{with_port}");
                let default_suffix = format!(":{port}");
                prop_assert!(with_port == target || with_port.ends_with(&default_suffix));
            }
        }
    }

    #[test]
    fn a_port_is_added_only_where_the_target_has_none() {
        let with = |t| with_default_port(t, 39539).unwrap();
        assert_eq!(with("localhost:39540"), "localhost:39540");
        assert_eq!(with("localhost"), "localhost:39539");
        assert_eq!(with("::1"), "[::1]:39539");
        assert_eq!(with("[::1]:40000"), "[::1]:40000");
        let t = UdpTarget::new("VMC receiver", "127.0.0.1", 39539).unwrap();
        assert_eq!(t.addr(), "127.0.0.1:39539".parse().unwrap());
    }

    #[test]
    fn a_bad_target_is_an_error_naming_it() {
        // (None of these asks a DNS server: the machine running the tests may have none.)
        for bad in ["127.0.0.1:99999", "127.0.0.1:port", "fe80::1:x", ""] {
            let e = UdpTarget::new("Live Link", bad, 11111)
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("Live Link {bad:?}")), "{e}");
        }
    }
}
