//! Who may watch and who may steer: the access token and the Origin check.
//!
//! On 127.0.0.1 only the people logged into the machine reach the server, so it needs nothing
//! more; bound to any other address anyone on the network could give the robot tasks, so the
//! server then refuses to start without a token ([`Access::token`]). With a token, commands and
//! task changes need it (401 without); read-only viewing needs it too unless
//! [`Access::public_view`] says otherwise. Browsers are kept from acting for another site by the
//! `Origin` check: a request a browser sends from a page must come from this server's own page
//! (its Host) or from an origin on the allow-list; requests without `Origin` (curl, scripts)
//! pass. Tokens are compared in constant time, so timing does not reveal how much of a guess was
//! right.

use crate::error::{ApiError, SetupError};
use axum::http::{HeaderMap, Method, header};
use subtle::ConstantTimeEq;

/// Shortest and longest token accepted.
pub const TOKEN_LEN: std::ops::RangeInclusive<usize> = 16..=256;

/// Access settings of the server.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Access {
    /// The token commands (and, unless `public_view`, viewing) need. `None`: everything is open,
    /// which [`crate::start`] allows only on a loopback address.
    pub token: Option<String>,
    /// With a token: the page, map and live stream without it (read-only). Default false.
    pub public_view: bool,
    /// Origins besides the server's own whose pages may use the API, e.g. `http://robot.lan:8080`.
    pub allowed_origins: Vec<String>,
}

/// What a request needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Need {
    /// The page's own files: harmless, and the page must load to pick up the token.
    Nothing,
    /// The map, the state, the plan, the live stream.
    View,
    /// Anything that changes what the robot does.
    Command,
}

/// The rights a request was given, for the handlers (the socket decides per message).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Rights {
    pub command: bool,
}

impl Need {
    pub fn of(method: &Method, path: &str) -> Need {
        let read = method == Method::GET || method == Method::HEAD;
        match path {
            "/" | "/index.html" | "/app.js" | "/style.css" | "/favicon.svg" if read => {
                Need::Nothing
            }
            _ if read => Need::View,
            _ => Need::Command,
        }
    }
}

impl Access {
    /// Checks the settings: a token of [`TOKEN_LEN`] URL-safe characters (it travels in URLs
    /// unencoded), and allow-listed origins of the form `scheme://host[:port]`.
    pub fn check(&self) -> Result<(), SetupError> {
        if let Some(t) = &self.token {
            let safe = t
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b'~'));
            if !TOKEN_LEN.contains(&t.len()) || !safe {
                return Err(SetupError::Token(format!(
                    "it must be {} to {} characters of A-Z a-z 0-9 - _ . ~ (got {} characters{})",
                    TOKEN_LEN.start(),
                    TOKEN_LEN.end(),
                    t.len(),
                    if safe { "" } else { ", some not URL-safe" }
                )));
            }
        }
        for o in &self.allowed_origins {
            let ok = o
                .split_once("://")
                .is_some_and(|(s, h)| !s.is_empty() && !h.is_empty() && !h.contains('/'));
            if !ok {
                return Err(SetupError::Origin(o.clone()));
            }
        }
        Ok(())
    }

    /// Whether the request carries the token (always true when there is none).
    pub(crate) fn authorized(&self, headers: &HeaderMap, query: Option<&str>) -> bool {
        let Some(token) = &self.token else {
            return true;
        };
        presented(headers, query).is_some_and(|p| p.as_bytes().ct_eq(token.as_bytes()).into())
    }

    /// The rights of a request needing `need`, or why it is refused.
    pub(crate) fn admit(
        &self,
        need: Need,
        headers: &HeaderMap,
        query: Option<&str>,
    ) -> Result<Rights, ApiError> {
        self.check_origin(headers)?;
        let command = self.authorized(headers, query);
        let allowed = match need {
            Need::Nothing => true,
            Need::View => command || self.public_view,
            Need::Command => command,
        };
        if !allowed {
            return Err(ApiError::Unauthorized(
                if presented(headers, query).is_some() {
                    "wrong access token".into()
                } else {
                    missing_token(need)
                },
            ));
        }
        Ok(Rights { command })
    }

    /// Refuses requests made by a page of another site: `Origin`, when a browser sends it, must
    /// name the host the request went to, or be on the allow-list.
    pub(crate) fn check_origin(&self, headers: &HeaderMap) -> Result<(), ApiError> {
        let Some(origin) = headers.get(header::ORIGIN) else {
            return Ok(());
        };
        let origin = origin.to_str().unwrap_or("");
        let host = headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .unwrap_or("");
        let origin_host = origin.split_once("://").map_or("", |(_, h)| h);
        let same = !host.is_empty() && origin_host.eq_ignore_ascii_case(host);
        let listed = self
            .allowed_origins
            .iter()
            .any(|o| o.trim_end_matches('/').eq_ignore_ascii_case(origin));
        if same || listed {
            Ok(())
        } else {
            Err(ApiError::Forbidden(crate::protocol::truncate(origin, 80)))
        }
    }
}

/// What a refused request is told.
pub(crate) fn missing_token(need: Need) -> String {
    let what = if need == Need::Command {
        "giving the robot commands"
    } else {
        "watching the robot"
    };
    format!(
        "{what} needs this server's access token: open the URL `appeal serve` printed \
         (http://HOST:PORT/?token=…), or send the header `Authorization: Bearer TOKEN`"
    )
}

/// The token a request presents: `Authorization: Bearer …`, `X-Appeal-Token`, or the `token`
/// query parameter (the only way a browser's WebSocket or image can carry it).
fn presented<'a>(headers: &'a HeaderMap, query: Option<&'a str>) -> Option<&'a str> {
    let bearer = headers
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| {
            v.split_once(' ')
                .filter(|(s, _)| s.eq_ignore_ascii_case("bearer"))
        })
        .map(|(_, t)| t.trim());
    let custom = headers
        .get("x-appeal-token")
        .and_then(|v| v.to_str().ok())
        .map(str::trim);
    let query = query.and_then(|q| q.split('&').find_map(|kv| kv.strip_prefix("token=")));
    bearer.or(custom).or(query)
}

/// A new random token: 32 bytes from the operating system's generator, as 64 hex digits.
pub fn generate_token() -> Result<String, SetupError> {
    let mut bytes = [0u8; 32];
    getrandom::fill(&mut bytes).map_err(|e| SetupError::Token(format!("no random bytes: {e}")))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    fn with(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, HeaderValue::from_str(v).unwrap());
        }
        h
    }

    #[test]
    fn generated_tokens_are_long_random_and_accepted() {
        let (a, b) = (generate_token().unwrap(), generate_token().unwrap());
        assert_eq!(a.len(), 64);
        assert_ne!(a, b);
        let access = Access {
            token: Some(a.clone()),
            ..Access::default()
        };
        access.check().unwrap();
        let h = with(&[("authorization", &format!("Bearer {a}"))]);
        assert!(access.authorized(&h, None));
        assert!(access.authorized(&HeaderMap::new(), Some(&format!("x=1&token={a}"))));
        assert!(!access.authorized(&HeaderMap::new(), Some(&format!("token={b}"))));
        assert!(!access.authorized(&HeaderMap::new(), Some(&a[..63])));
        assert!(!access.authorized(&HeaderMap::new(), None));
    }

    #[test]
    fn bad_tokens_and_origins_are_refused_at_start() {
        for t in [
            "short",
            "has space in it 1234",
            &"x".repeat(300),
            "naïve-token-12345",
        ] {
            let a = Access {
                token: Some(t.into()),
                ..Access::default()
            };
            assert!(matches!(a.check(), Err(SetupError::Token(_))), "{t}");
        }
        let a = Access {
            allowed_origins: vec!["robot.lan".into()],
            ..Access::default()
        };
        assert!(matches!(a.check(), Err(SetupError::Origin(_))));
    }

    #[test]
    fn origins_must_match_the_host_or_the_list() {
        let a = Access {
            allowed_origins: vec!["https://ops.example/".into()],
            ..Access::default()
        };
        let host = ("host", "127.0.0.1:8080");
        assert!(a.check_origin(&with(&[host])).is_ok());
        assert!(
            a.check_origin(&with(&[host, ("origin", "http://127.0.0.1:8080")]))
                .is_ok()
        );
        assert!(
            a.check_origin(&with(&[host, ("origin", "https://ops.example")]))
                .is_ok()
        );
        for bad in ["http://evil.example", "null", "http://127.0.0.1:9999"] {
            assert!(
                a.check_origin(&with(&[host, ("origin", bad)])).is_err(),
                "{bad}"
            );
        }
    }
}
