//! The wizard's page: plain HTML, CSS and JavaScript (SVG for the map and the FSAs), no build
//! step, compiled into the binary from `page/` and served as it is.

use axum::http::header::{CACHE_CONTROL, CONTENT_TYPE};
use axum::response::{IntoResponse, Response};

/// The page's files: (path, media type, content).
pub const ASSETS: &[(&str, &str, &str)] = &[
    ("/", "text/html; charset=utf-8", include_str!("../page/index.html")),
    ("/app.css", "text/css; charset=utf-8", include_str!("../page/app.css")),
    ("/js/api.js", "text/javascript; charset=utf-8", include_str!("../page/js/api.js")),
    ("/js/map.js", "text/javascript; charset=utf-8", include_str!("../page/js/map.js")),
    ("/js/fsa.js", "text/javascript; charset=utf-8", include_str!("../page/js/fsa.js")),
    ("/js/app.js", "text/javascript; charset=utf-8", include_str!("../page/js/app.js")),
];

/// The asset at a path, if there is one.
pub fn asset(path: &str) -> Option<Response> {
    let path = if path == "/index.html" { "/" } else { path };
    let (_, media, body) = ASSETS.iter().find(|(p, _, _)| *p == path)?;
    Some(([(CONTENT_TYPE, *media), (CACHE_CONTROL, "no-cache")], *body).into_response())
}
