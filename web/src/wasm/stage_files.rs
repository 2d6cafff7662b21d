//! The stage page's library files: models and sets fetched from the bridge, read, put on the
//! GPU with their textures (decoded by the browser, `kehastusDecodeImage`), followed as the
//! show changes what it wants (`stage_models` decides what), and freed when unwanted.

use std::cell::RefCell;
use std::rc::Rc;

use shared::avatar::mesh::SkinnedMesh;
use shared::avatar::model::AvatarModel;
use shared::avatar::scenery::SetScene;
use shared::avatar::texture::{MAX_TEXTURE_SIDE, Texture, TextureData};
use wasm_bindgen::JsCast as _;
use wasm_bindgen::prelude::*;
use wasm_bindgen_futures::JsFuture;

use super::gpu::Renderer;
use crate::render::{MeshId, TextureId};
use crate::stage_models::{self, StageModels};

/// The meshes and textures of a model or a set on the GPU.
pub(super) struct GpuMeshes {
    pub(super) meshes: Vec<MeshId>,
    /// Per texture of the file; `None` while the browser decodes it (or if it could not).
    textures: Vec<Option<TextureId>>,
    /// Tells this load's late texture decodes from another load of the same name.
    pub(super) generation: u64,
}

/// A texture decoded by the browser: file name, load generation, texture index, pixels.
pub(super) type DecodedTexture = (String, u64, usize, Result<Texture, String>);

impl GpuMeshes {
    /// Puts `meshes` on the GPU; textures still to decode are sent to the browser's decoder and
    /// arrive in `decoded`, tagged with `name` and `generation`.
    fn new(
        renderer: &mut Renderer,
        (meshes, textures): (&[SkinnedMesh], &[TextureData]),
        (name, generation): (&str, u64),
        decoded: &Decoded,
    ) -> Self {
        let mut uploaded = Vec::with_capacity(textures.len());
        for (index, texture) in textures.iter().enumerate() {
            uploaded.push(match texture {
                TextureData::Rgba(rgba) => Some(renderer.upload_texture(rgba)),
                TextureData::Encoded { mime_type, bytes } => {
                    spawn_decode(
                        (name.to_owned(), generation, index),
                        mime_type,
                        bytes.clone(),
                        decoded.clone(),
                    );
                    None
                }
            });
        }
        Self {
            meshes: renderer.upload_meshes(meshes, &uploaded),
            textures: uploaded,
            generation,
        }
    }

    /// A texture the browser decoded: uploaded and given to the meshes (of `meshes`, the file's)
    /// that use it.
    pub(super) fn texture_decoded(
        &mut self,
        renderer: &mut Renderer,
        meshes: &[SkinnedMesh],
        index: usize,
        texture: &Texture,
    ) {
        let Some(slot) = self.textures.get_mut(index) else {
            return;
        };
        if let Some(old) = slot.take() {
            renderer.release_texture(old);
        }
        let id = renderer.upload_texture(texture);
        *slot = Some(id);
        for (mesh, gpu) in meshes.iter().zip(&self.meshes) {
            if mesh.texture == Some(index) {
                renderer.set_mesh_texture(*gpu, Some(id));
            }
        }
    }

    fn release(self, renderer: &mut Renderer) {
        for mesh in self.meshes {
            renderer.release_mesh(mesh);
        }
        for texture in self.textures.into_iter().flatten() {
            renderer.release_texture(texture);
        }
    }
}

/// A library file read and put on the GPU: a model or a set.
pub(super) trait Loaded: Sized {
    /// Its library's folder, and what the log calls one.
    const FOLDER: &'static str;
    /// Reads the file and puts it on the GPU (its textures as [`GpuMeshes::new`] says).
    /// Buffers beside a .gltf are not fetched: the libraries hold single files.
    fn load(
        renderer: &mut Renderer,
        bytes: &[u8],
        tag: (&str, u64),
        decoded: &Decoded,
    ) -> Result<Self, String>;
    /// Its meshes on the GPU.
    fn gpu(&self) -> &GpuMeshes;
    /// Its meshes on the GPU, to give decoded textures to.
    fn gpu_mut(&mut self) -> (&mut GpuMeshes, &[SkinnedMesh]);
    /// Frees what it holds on the GPU.
    fn release(self, renderer: &mut Renderer);
}

/// A model read and put on the GPU.
pub(super) struct LoadedModel {
    pub(super) model: AvatarModel,
    pub(super) gpu: GpuMeshes,
}

impl Loaded for LoadedModel {
    const FOLDER: &'static str = "models";

    fn load(
        renderer: &mut Renderer,
        bytes: &[u8],
        tag: (&str, u64),
        decoded: &Decoded,
    ) -> Result<Self, String> {
        let model = AvatarModel::load(bytes, &|_| None).map_err(|e| e.to_string())?;
        if model.meshes.is_empty() {
            return Err("it has no skinned mesh".to_owned());
        }
        for warning in &model.warnings {
            log::warn!("{warning}");
        }
        let gpu = GpuMeshes::new(renderer, (&model.meshes, &model.textures), tag, decoded);
        Ok(Self { model, gpu })
    }

    fn gpu(&self) -> &GpuMeshes {
        &self.gpu
    }

    fn gpu_mut(&mut self) -> (&mut GpuMeshes, &[SkinnedMesh]) {
        (&mut self.gpu, &self.model.meshes)
    }

    fn release(self, renderer: &mut Renderer) {
        self.gpu.release(renderer);
    }
}

/// A set read and put on the GPU.
pub(super) struct LoadedSet {
    pub(super) scene: SetScene,
    pub(super) gpu: GpuMeshes,
}

impl Loaded for LoadedSet {
    const FOLDER: &'static str = "sets";

    fn load(
        renderer: &mut Renderer,
        bytes: &[u8],
        tag: (&str, u64),
        decoded: &Decoded,
    ) -> Result<Self, String> {
        let scene = SetScene::load(bytes, &|_| None).map_err(|e| e.to_string())?;
        for warning in &scene.warnings {
            log::warn!("{warning}");
        }
        let gpu = GpuMeshes::new(renderer, (&scene.meshes, &scene.textures), tag, decoded);
        Ok(Self { scene, gpu })
    }

    fn gpu(&self) -> &GpuMeshes {
        &self.gpu
    }

    fn gpu_mut(&mut self) -> (&mut GpuMeshes, &[SkinnedMesh]) {
        (&mut self.gpu, &self.scene.meshes)
    }

    fn release(self, renderer: &mut Renderer) {
        self.gpu.release(renderer);
    }
}

/// Textures the browser decoded, waiting to be uploaded.
pub(super) type Decoded = Rc<RefCell<Vec<DecodedTexture>>>;

/// One library as the page follows it: its files, and the fetched ones waiting to be read.
pub(super) struct Followed<T> {
    pub(super) files: StageModels<T>,
    inbox: Inbox,
}

impl<T> Default for Followed<T> {
    fn default() -> Self {
        Self {
            files: StageModels::default(),
            inbox: Rc::default(),
        }
    }
}

impl<T: Loaded> Followed<T> {
    /// Follows the files `wanted`, as `listing` lists them: fetches the new or changed ones,
    /// frees the unwanted ones.
    pub(super) fn follow<'a>(
        &mut self,
        wanted: Vec<String>,
        listing: impl Fn(&str) -> stage_models::Listed<'a>,
        renderer: &mut Renderer,
    ) {
        let (fetch, freed) = self.files.follow_wanted(wanted, listing);
        for (name, size_bytes) in fetch {
            spawn_fetch(T::FOLDER, name, size_bytes, self.inbox.clone());
        }
        for file in freed {
            file.release(renderer);
        }
    }

    /// Reads the files fetched meanwhile; `next_generation` tags each load.
    pub(super) fn read_arrived(
        &mut self,
        renderer: &mut Renderer,
        next_generation: &mut u64,
        decoded: &Decoded,
    ) {
        let arrived: Vec<_> = self.inbox.borrow_mut().drain(..).collect();
        for (name, bytes) in arrived {
            let generation = *next_generation;
            *next_generation += 1;
            let loaded =
                bytes.and_then(|bytes| T::load(renderer, &bytes, (&name, generation), decoded));
            match &loaded {
                Ok(file) => log::info!(
                    "{} {name} ready ({} meshes)",
                    T::FOLDER,
                    file.gpu().meshes.len()
                ),
                Err(reason) => log::error!("{} {name} cannot be shown: {reason}", T::FOLDER),
            }
            if let Some(unwanted) = self.files.loaded(&name, loaded) {
                unwanted.release(renderer);
            }
        }
    }

    /// The loaded file of `name` whose load `generation` was, if any.
    pub(super) fn loaded_mut(
        &mut self,
        name: &str,
        generation: u64,
    ) -> Option<(&mut GpuMeshes, &[SkinnedMesh])> {
        self.files
            .ready_mut(name)
            .filter(|file| file.gpu().generation == generation)
            .map(Loaded::gpu_mut)
    }
}

/// Fetched library files waiting to be read, by name.
pub(super) type Inbox = Rc<RefCell<Vec<(String, Result<Vec<u8>, String>)>>>;

/// Has the page's `kehastusDecodeImage` decode a texture, into `decoded`.
fn spawn_decode(
    (name, generation, index): (String, u64, usize),
    mime_type: &str,
    bytes: Vec<u8>,
    decoded: Rc<RefCell<Vec<DecodedTexture>>>,
) {
    let mime_type = mime_type.to_owned();
    wasm_bindgen_futures::spawn_local(async move {
        let result = decode_in_browser(&bytes, &mime_type).await;
        decoded.borrow_mut().push((name, generation, index, result));
    });
}

async fn decode_in_browser(bytes: &[u8], mime_type: &str) -> Result<Texture, String> {
    let js_error = |err: JsValue| format!("{err:?}");
    let window = web_sys::window().ok_or("no window")?;
    let decode: js_sys::Function = js_sys::Reflect::get(&window, &"kehastusDecodeImage".into())
        .map_err(js_error)?
        .dyn_into()
        .map_err(|_| "the page has no kehastusDecodeImage".to_owned())?;
    let promise: js_sys::Promise = decode
        .call3(
            &window,
            &js_sys::Uint8Array::from(bytes),
            &mime_type.into(),
            &f64::from(MAX_TEXTURE_SIDE).into(),
        )
        .map_err(js_error)?
        .dyn_into()
        .map_err(js_error)?;
    let image = JsFuture::from(promise).await.map_err(js_error)?;
    let field = |key: &str| js_sys::Reflect::get(&image, &key.into()).map_err(js_error);
    let width = field("width")?.as_f64().ok_or("no width")? as u32;
    let height = field("height")?.as_f64().ok_or("no height")? as u32;
    let rgba = js_sys::Uint8ClampedArray::from(field("data")?).to_vec();
    if rgba.len() != (width * height * 4) as usize {
        return Err(format!("{width}×{height} pixels but {} bytes", rgba.len()));
    }
    Ok(Texture {
        width,
        height,
        rgba,
    })
}

/// Fetches `/LIBRARY/NAME` (`models`, `sets`) into the inbox (the size in the URL defeats a
/// stale browser cache).
fn spawn_fetch(library: &'static str, name: String, size_bytes: u64, inbox: Inbox) {
    wasm_bindgen_futures::spawn_local(async move {
        let path: String = js_sys::encode_uri_component(&name).into();
        let result = fetch_bytes(&format!("/{library}/{path}?v={size_bytes}")).await;
        inbox.borrow_mut().push((name, result));
    });
}

async fn fetch_bytes(url: &str) -> Result<Vec<u8>, String> {
    let js_error = |err: JsValue| format!("{err:?}");
    let window = web_sys::window().ok_or("no window")?;
    let response: web_sys::Response = JsFuture::from(window.fetch_with_str(url))
        .await
        .map_err(js_error)?
        .dyn_into()
        .map_err(js_error)?;
    if !response.ok() {
        return Err(format!(
            "the bridge answered {} {}",
            response.status(),
            response.status_text()
        ));
    }
    let buffer = JsFuture::from(response.array_buffer().map_err(js_error)?)
        .await
        .map_err(js_error)?;
    Ok(js_sys::Uint8Array::new(&buffer).to_vec())
}
