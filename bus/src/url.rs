use crate::BusError;

/// Which backend a URL names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    /// `inproc` or `inproc://NAME`: in-process.
    Inproc,
    /// `udpm://GROUP:PORT?opts`: LCM UDP multicast.
    Udpm,
    /// `memq://`: LCM's in-process queue.
    Memq,
    /// `file:///PATH?mode=r|w&speed=X`: LCM's log-file provider.
    File,
    /// `zenoh` or `zenoh://…`: a Zenoh session.
    Zenoh,
}

/// A parsed bus URL: the scheme and what follows `://`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BusUrl {
    pub scheme: Scheme,
    /// Everything after `scheme://` (empty when the URL is the bare scheme).
    pub rest: String,
    /// The URL as given.
    pub original: String,
}

impl BusUrl {
    /// Parses `url`; the bare words `inproc` and `zenoh` count as URLs.
    pub fn parse(url: &str) -> Result<Self, BusError> {
        let (scheme, rest) = match url.split_once("://") {
            Some((s, r)) => (s, r),
            None => (url, ""),
        };
        let scheme = match scheme {
            "inproc" => Scheme::Inproc,
            "udpm" => Scheme::Udpm,
            "memq" => Scheme::Memq,
            "file" => Scheme::File,
            "zenoh" => Scheme::Zenoh,
            _ => {
                return Err(BusError::BadUrl {
                    url: url.to_owned(),
                    reason: "expected inproc[://NAME], udpm://GROUP:PORT, memq://, \
                             file:///PATH or zenoh"
                        .to_owned(),
                })
            }
        };
        if scheme == Scheme::Udpm && rest.is_empty() && !url.contains("://") {
            return Err(BusError::BadUrl {
                url: url.to_owned(),
                reason: "udpm needs a group and port, e.g. udpm://239.255.76.67:7667?ttl=0"
                    .to_owned(),
            });
        }
        Ok(Self {
            scheme,
            rest: rest.to_owned(),
            original: url.to_owned(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemes() {
        assert_eq!(BusUrl::parse("inproc").unwrap().scheme, Scheme::Inproc);
        let u = BusUrl::parse("inproc://trial-3").unwrap();
        assert_eq!((u.scheme, u.rest.as_str()), (Scheme::Inproc, "trial-3"));
        let u = BusUrl::parse("udpm://239.255.76.67:7667?ttl=0").unwrap();
        assert_eq!(u.scheme, Scheme::Udpm);
        assert_eq!(u.rest, "239.255.76.67:7667?ttl=0");
        assert_eq!(BusUrl::parse("memq://").unwrap().scheme, Scheme::Memq);
        assert_eq!(
            BusUrl::parse("file:///tmp/x.lcm?mode=r").unwrap().scheme,
            Scheme::File
        );
        assert_eq!(BusUrl::parse("zenoh").unwrap().scheme, Scheme::Zenoh);
    }

    #[test]
    fn unknown_scheme_is_an_error_naming_the_choices() {
        let e = BusUrl::parse("tcp://1.2.3.4").unwrap_err().to_string();
        assert!(e.contains("tcp://1.2.3.4") && e.contains("udpm://"), "{e}");
        assert!(BusUrl::parse("udpm").is_err());
    }
}
