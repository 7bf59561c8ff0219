// Layouts for the job: "desk" (map in the middle, panels around it) and "HUD" (the front camera
// large across the top with the HUD over it, the rest below). Narrow screens (phone, tablet)
// get one or two columns from style.css / ops.css in either. The choice is kept per browser;
// ?layout=hud or ?layout=desk in the address chooses too.

const KEY = "rovnav.layout";

export class Layout {
  constructor(header, videoPanel) {
    this.panel = videoPanel;
    this.home = { parent: videoPanel.parentElement, next: videoPanel.nextElementSibling };
    this.stage = document.createElement("section");
    this.stage.id = "hud-stage";
    this.stage.hidden = true;
    document.querySelector("main").prepend(this.stage);
    this.button = document.createElement("button");
    this.button.id = "btn-layout";
    this.button.type = "button";
    this.button.title = "switch between the desk and the video-first HUD layout";
    this.button.addEventListener("click", () => this.set(this.mode === "hud" ? "desk" : "hud"));
    header.querySelector("h1").after(this.button);
    const asked = new URLSearchParams(location.search).get("layout");
    let saved = null;
    try { saved = localStorage.getItem(KEY); } catch { /* storage off: the default */ }
    this.set(asked === "hud" || asked === "desk" ? asked : saved === "hud" ? "hud" : "desk");
  }

  set(mode) {
    this.mode = mode;
    document.body.classList.toggle("layout-hud", mode === "hud");
    if (mode === "hud") this.stage.append(this.panel);
    else this.home.parent.insertBefore(this.panel, this.home.next);
    this.stage.hidden = mode !== "hud";
    this.button.textContent = mode === "hud" ? "Desk layout" : "HUD layout";
    try { localStorage.setItem(KEY, mode); } catch { /* not kept */ }
    window.dispatchEvent(new Event("resize"));
  }
}
