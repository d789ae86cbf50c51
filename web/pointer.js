// Pointer input shared by the canvas views.

// A press that moves less than this is a click, not a drag.
export const DRAG_PIXELS = 4;

// The event's position in the canvas's own pixels, whatever its size on the page.
export function canvasPoint(canvas, e) {
  const r = canvas.getBoundingClientRect();
  return [(e.clientX - r.left) * canvas.width / r.width, (e.clientY - r.top) * canvas.height / r.height];
}
