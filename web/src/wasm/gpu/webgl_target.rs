//! Into a WebGL2 canvas: straight into the canvas's own framebuffer.
//!
//! wgpu's GL backend would draw into a texture of its own and blit it to the canvas every
//! frame; on a software rasterizer that full-screen copy cost about 12 ms of the GPU process's
//! main thread per frame (all the stage's extra cost over three.js, which draws into the canvas:
//! docs/BENCHMARKS.md). So the stage draws into the canvas's framebuffer (wgpu-hal's
//! "default framebuffer" texture) and the browser shows it when the frame's task ends. That
//! framebuffer's rows run bottom-up ([`RowOrder::BottomUp`]), and it brings its own depth
//! buffer: the context asks for one, and wgpu binds no attachment of its own to it.

use wasm_bindgen::{JsCast as _, JsValue};

use crate::render::{RowOrder, target_descriptor};

/// The canvas's framebuffer, as a wgpu texture.
pub struct CanvasTarget {
    canvas: web_sys::HtmlCanvasElement,
    /// Not drawn into: the device's GL context came with it, and it is kept with the device.
    _surface: wgpu::Surface<'static>,
    texture: wgpu::Texture,
    size: (u32, u32),
}

/// One frame's target: the canvas's framebuffer, shown by the browser, not presented.
pub struct Frame {
    view: wgpu::TextureView,
}

impl Frame {
    pub fn view(&self) -> &wgpu::TextureView {
        &self.view
    }

    pub fn present(self, _queue: &wgpu::Queue) {}
}

/// The canvas's framebuffer's format as wgpu sees it: plain 8-bit RGBA (the shaders encode
/// sRGB themselves).
const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

impl CanvasTarget {
    /// Creates the canvas's WebGL2 context before wgpu asks for one (a canvas has a single
    /// context: wgpu then gets this one), with the framebuffer the stage draws into: opaque
    /// (composited without blending, as three.js's default canvas is), a depth buffer, no
    /// stencil and no multisampling.
    pub fn prepare(canvas: &web_sys::HtmlCanvasElement) -> Result<(), String> {
        let options = js_sys::Object::new();
        for (key, value) in [
            ("alpha", JsValue::FALSE),
            ("depth", JsValue::TRUE),
            ("stencil", JsValue::FALSE),
            ("antialias", JsValue::FALSE),
            ("preserveDrawingBuffer", JsValue::FALSE),
            ("powerPreference", JsValue::from_str("high-performance")),
        ] {
            js_sys::Reflect::set(&options, &JsValue::from_str(key), &value)
                .map_err(|err| format!("cannot set up the WebGL2 context's options: {err:?}"))?;
        }
        let context = match canvas.get_context_with_context_options("webgl2", &options) {
            Ok(Some(context)) => context,
            Ok(None) => return Err("the browser has no WebGL2 for this canvas".to_owned()),
            Err(err) => return Err(format!("the browser refused a WebGL2 context: {err:?}")),
        };
        // The page's glue keeps wgpu's per-pass draw-buffer call valid for the canvas's
        // framebuffer (www/stage.js); without it the stage still draws, with a warning a frame.
        let window = web_sys::window().ok_or("no window")?;
        let glue = js_sys::Reflect::get(&window, &JsValue::from_str("kehastusDrawIntoCanvas"))
            .ok()
            .and_then(|f| f.dyn_into::<js_sys::Function>().ok());
        match glue {
            Some(glue) => glue
                .call1(&window, &context)
                .map(|_| ())
                .map_err(|err| format!("the page could not prepare the WebGL2 canvas: {err:?}")),
            None => {
                web_sys::console::warn_1(&JsValue::from_str(
                    "[kehastus] the page has no kehastusDrawIntoCanvas: WebGL2 will warn every frame",
                ));
                Ok(())
            }
        }
    }

    pub fn new(
        canvas: web_sys::HtmlCanvasElement,
        surface: wgpu::Surface<'static>,
        _adapter: &wgpu::Adapter,
        device: &wgpu::Device,
        size: (u32, u32),
    ) -> Result<Self, String> {
        canvas.set_width(size.0);
        canvas.set_height(size.1);
        Ok(Self {
            canvas,
            _surface: surface,
            texture: canvas_framebuffer(device, size),
            size,
        })
    }

    pub fn format(&self) -> wgpu::TextureFormat {
        FORMAT
    }

    pub fn row_order(&self) -> RowOrder {
        RowOrder::BottomUp
    }

    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// Resizes the canvas's framebuffer (the browser reallocates it) and wgpu's view of it.
    pub fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) {
        self.canvas.set_width(size.0);
        self.canvas.set_height(size.1);
        self.texture = canvas_framebuffer(device, size);
        self.size = size;
    }

    pub fn frame(&mut self, _device: &wgpu::Device) -> Option<Frame> {
        let view = self
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        Some(Frame { view })
    }
}

/// wgpu's handle on the canvas's framebuffer of `size` pixels.
#[expect(
    unsafe_code,
    reason = "wgpu offers the GL default framebuffer only as a hal texture"
)]
fn canvas_framebuffer(device: &wgpu::Device, (width, height): (u32, u32)) -> wgpu::Texture {
    let descriptor = target_descriptor(
        "canvas framebuffer",
        (width, height),
        FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    );
    // SAFETY: the default framebuffer is no GL object of its own: it is the framebuffer of
    // the context this device was created on (the canvas's, from `prepare`). The descriptor
    // is the canvas's size (set just before) and a format its colour buffer stores; it is a
    // render attachment only, and every pass the stage draws clears it first, so its starting
    // contents are never read.
    unsafe {
        device.create_texture_from_hal::<wgpu::hal::api::Gles>(
            wgpu::hal::gles::Texture::default_framebuffer(FORMAT),
            &descriptor,
            wgpu::TextureUses::UNINITIALIZED,
        )
    }
}
