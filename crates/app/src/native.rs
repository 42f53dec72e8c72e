//! The sketcher's platform on the desktop: native file dialogs (rfd), atomic writes, files dropped
//! on the window read at once; the session is kept by eframe's storage.

use eframe::egui;

use crate::ui::platform::{Opened, Platform, PlatformError, Target, Written};

/// The desktop platform.
#[derive(Debug, Default)]
pub struct Native;

/// Reads the mechanism file at `path` as text.
///
/// # Errors
/// When it cannot be read or is not UTF-8 text.
pub fn read_text(path: &std::path::Path) -> Result<Opened, PlatformError> {
    let name = path.display().to_string();
    let read = |why: String| PlatformError::Read {
        name: name.clone(),
        why,
    };
    let bytes = crate::record::read_input(path).map_err(|e| read(e.to_string()))?;
    let text = String::from_utf8(bytes).map_err(|e| read(format!("not a text file ({e})")))?;
    Ok(Opened {
        name: name.clone(),
        text,
        path: Some(name),
    })
}

impl Platform for Native {
    fn open_dialog(&mut self) -> Result<Option<Opened>, PlatformError> {
        let Some(p) = rfd::FileDialog::new()
            .add_filter("mechanism", &["json"])
            .pick_file()
        else {
            return Ok(None);
        };
        read_text(&p).map(Some)
    }

    fn read_dropped(&mut self, file: egui::DroppedFileHandle) -> Result<Option<Opened>, PlatformError> {
        let name = file.path().display().to_string();
        let read = |why: String| PlatformError::Read {
            name: name.clone(),
            why,
        };
        let bytes = file.bytes().map_err(read)?;
        let text = String::from_utf8(bytes).map_err(|e| read(format!("not a text file ({e})")))?;
        Ok(Some(Opened {
            name: name.clone(),
            text,
            path: Some(name.clone()),
        }))
    }

    fn write(&mut self, target: Target<'_>, bytes: &[u8]) -> Result<Written, PlatformError> {
        let path = match target.path {
            Some(p) => std::path::PathBuf::from(p),
            None => match rfd::FileDialog::new()
                .add_filter(target.kind, &[target.ext])
                .set_file_name(target.name)
                .save_file()
            {
                Some(p) => p,
                None => return Ok(Written::Cancelled),
            },
        };
        let name = path.display().to_string();
        crate::record::write_atomic(&path, bytes).map_err(|e| PlatformError::Write {
            name: name.clone(),
            why: e.to_string(),
        })?;
        Ok(Written::To(name))
    }

    fn share_link(&mut self, fragment: &str) -> String {
        share_address(std::env::var("NBAR_WEB_URL").ok().as_deref(), fragment)
    }
}

/// Where the web sketcher is served when `NBAR_WEB_URL` does not say: the address `scripts/web.sh`
/// serves it on.
pub const DEFAULT_WEB_ADDRESS: &str = "http://127.0.0.1:8080/";

/// The whole share link of `fragment` on the desktop: the web sketcher's address (`page`, from
/// `NBAR_WEB_URL`, else [`DEFAULT_WEB_ADDRESS`]; any fragment it has is replaced) followed by
/// `#fragment`, so that pasting it in a browser opens the sketch.
pub fn share_address(page: Option<&str>, fragment: &str) -> String {
    let page = page
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .unwrap_or(DEFAULT_WEB_ADDRESS);
    let base = page.split('#').next().unwrap_or(page);
    format!("{base}#{fragment}")
}

impl crate::ui::NbarApp {
    /// The app on `session`, without a GPU (the canvas then says so), on the desktop platform.
    pub fn with_session(session: crate::ui::Session) -> crate::ui::NbarApp {
        crate::ui::NbarApp::on(session, Box::new(Native))
    }
}

/// The session eframe's storage kept: JSON (as the app writes it), else the RON of earlier versions.
fn stored_session(storage: Option<&dyn eframe::Storage>) -> Option<crate::ui::Session> {
    let storage = storage?;
    let json = storage.get_string(crate::ui::STORAGE_KEY)?;
    serde_json::from_str(&json)
        .ok()
        .or_else(|| eframe::get_value(storage, crate::ui::STORAGE_KEY))
}

/// Why the sketcher's window could not be opened.
#[derive(Debug, thiserror::Error)]
#[error("cannot open the sketcher window: {0}")]
pub struct WindowError(String);

/// Opens the sketcher in a window (wgpu backend), on `file` if given. Returns when the window closes.
///
/// # Errors
/// When no window or GPU surface can be made.
pub fn run_native(file: Option<&std::path::Path>) -> Result<(), WindowError> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("nbar")
            .with_inner_size([1280.0, 800.0]),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let file = file.map(|p| p.to_path_buf());
    eframe::run_native(
        "nbar",
        options,
        Box::new(move |cc| {
            let session = stored_session(cc.storage);
            let mut app = crate::ui::NbarApp::new(cc, Box::new(Native), session);
            if let Some(p) = &file {
                match read_text(p) {
                    Ok(f) => app.execute(crate::ui::Command::OpenText {
                        name: f.name,
                        text: f.text,
                        path: f.path,
                    }),
                    Err(e) => app.status = e.to_string(),
                }
            }
            Ok(Box::new(app))
        }),
    )
    .map_err(|e| WindowError(e.to_string()))
}
