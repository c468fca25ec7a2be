//! The specimen view: drawn by the offscreen renderer's `SceneRenderer` inside egui's render
//! pass (a wgpu paint callback), panned, zoomed and picked.

use super::*;

/// The paint callback: uploads the instance lists and draws them in egui's render pass.
struct ViewportPaint {
    geometry: Arc<DrawList>,
    camera: crate::app::render::Camera,
    outline_px: f32,
}

impl egui_wgpu::CallbackTrait for ViewportPaint {
    fn prepare(
        &self,
        device: &egui_wgpu::wgpu::Device,
        queue: &egui_wgpu::wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut egui_wgpu::wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<egui_wgpu::wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<SceneRenderer>() {
            let size = (self.camera.width as f32, self.camera.height as f32);
            r.prepare(
                device,
                queue,
                &self.geometry,
                &self.camera,
                size,
                self.outline_px,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut egui_wgpu::wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<SceneRenderer>() {
            r.paint(pass);
        }
    }
}

impl App {
    pub(super) fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let size = (rect.width() as f64, rect.height() as f64);
        self.last_viewport = size;
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_rgb(255, 255, 255));
        let Some(snap) = &self.snap else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                &self.status,
                egui::FontId::proportional(18.0),
                egui::Color32::DARK_GRAY,
            );
            return;
        };
        let view = self.view.get_or_insert_with(|| View::fit(snap, size));
        let rel = |p: egui::Pos2| {
            (
                (p.x - rect.center().x) as f64,
                (p.y - rect.center().y) as f64,
            )
        };
        if response.dragged() {
            let d = response.drag_delta();
            view.pan((d.x as f64, d.y as f64));
        }
        if response.double_clicked() {
            *view = View::fit(snap, size);
        }
        if let Some(pos) = response.hover_pos() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y) as f64;
            if scroll != 0.0 {
                view.zoom((scroll * 0.003).exp(), rel(pos));
            }
        }
        let ppp = ui.ctx().pixels_per_point() as f64;
        let camera = view.camera(size, ppp);
        if self.geometry_dirty {
            self.style.long_side_px = camera.width.max(camera.height);
            self.geometry = Arc::new(DrawList::build(snap, &self.style));
            self.geometry_dirty = false;
        }
        if self.can_draw {
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                rect,
                ViewportPaint {
                    geometry: self.geometry.clone(),
                    camera,
                    outline_px: if self.style.outlines { ppp as f32 } else { 0.0 },
                },
            ));
        }
        // What is under the pointer.
        if let Some(pos) = response.hover_pos() {
            let world = view.world(rel(pos));
            let reach = 6.0 / view.points_per_m;
            let text = if let Some(k) = pick_crack(snap, world, reach) {
                let c = &snap.cracks[k];
                Some(format!(
                    "crack {k}: {:?}\nbroke at step {}\naxial stress then {:.1} MPa\nat ({:.2}, {:.2}) mm",
                    c.kind,
                    c.step,
                    c.stress as f64 / MPA,
                    c.centre[0] * 1e3,
                    c.centre[1] * 1e3
                ))
            } else {
                pick_particle(snap, world).map(|i| {
                    format!(
                        "particle {i}\nradius {:.3} mm\nat ({:.2}, {:.2}) mm\ndisplacement {:.4} mm\nmean stress {:.1} MPa\nbroken bonds {}",
                        snap.radius[i] * 1e3,
                        snap.pos[i][0] * 1e3,
                        snap.pos[i][1] * 1e3,
                        snap.displacement[i] * 1e3,
                        snap.mean_stress[i] as f64 / MPA,
                        snap.broken_bonds[i]
                    )
                })
            };
            if let Some(t) = text {
                let font = egui::FontId::monospace(12.0);
                let galley =
                    ui.painter()
                        .layout_no_wrap(t, font, egui::Color32::from_rgb(20, 20, 20));
                let at = pos + egui::vec2(14.0, 14.0);
                let bg = egui::Rect::from_min_size(at, galley.size()).expand(4.0);
                ui.painter().rect_filled(
                    bg,
                    3.0,
                    egui::Color32::from_rgba_unmultiplied(255, 255, 230, 235),
                );
                ui.painter().galley(at, galley, egui::Color32::BLACK);
            }
        }
        // Scale bar, as in the offscreen pictures.
        let (len, label) =
            crate::app::render::overlay::scale_bar_length(0.25 * size.0 / view.points_per_m);
        let px = (len * view.points_per_m) as f32;
        let y = rect.bottom() - 18.0;
        let x = rect.left() + 14.0;
        let ink = egui::Stroke::new(3.0, egui::Color32::from_rgb(30, 30, 30));
        ui.painter()
            .line_segment([egui::pos2(x, y), egui::pos2(x + px, y)], ink);
        ui.painter().text(
            egui::pos2(x + px + 8.0, y),
            egui::Align2::LEFT_CENTER,
            label,
            egui::FontId::proportional(13.0),
            egui::Color32::from_rgb(30, 30, 30),
        );
        if let Some((lo, hi)) = self.geometry.range {
            let f = self.style.field;
            ui.painter().text(
                egui::pos2(rect.right() - 10.0, y),
                egui::Align2::RIGHT_CENTER,
                format!(
                    "{} {}: {:.3} … {:.3} ({})",
                    f.name(),
                    f.unit(),
                    lo * f.scale(),
                    hi * f.scale(),
                    self.style.colormap.name()
                ),
                egui::FontId::proportional(13.0),
                egui::Color32::from_rgb(30, 30, 30),
            );
        }
    }
}
