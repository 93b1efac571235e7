// The audible shallow-depth alarm: a 2 kHz beep pattern from Web Audio while the alarm is active
// and not acknowledged. Browsers allow sound only after a user gesture, so the first click or key
// on the console unlocks it; until then the alarm is visible only (the banner flashes).

export class Alarm {
  constructor() {
    this.ctx = null;
    this.timer = 0;
    this.active = false;
  }

  unlock() {
    if (this.ctx) return;
    try {
      const AC = window.AudioContext || window.webkitAudioContext;
      if (AC) this.ctx = new AC();
    } catch (e) {
      this.ctx = null;
    }
    if (this.active) this.start();
  }

  get sounding() {
    return this.active;
  }

  set(active) {
    if (active === this.active) return;
    this.active = active;
    if (active) this.start();
    else this.stop();
  }

  start() {
    this.stop();
    const beep = () => {
      if (!this.ctx || !this.active) return;
      const t = this.ctx.currentTime;
      const osc = this.ctx.createOscillator();
      const g = this.ctx.createGain();
      osc.frequency.value = 2000;
      g.gain.setValueAtTime(0.0001, t);
      g.gain.exponentialRampToValueAtTime(0.2, t + 0.01);
      g.gain.setValueAtTime(0.2, t + 0.18);
      g.gain.exponentialRampToValueAtTime(0.0001, t + 0.2);
      osc.connect(g).connect(this.ctx.destination);
      osc.start(t);
      osc.stop(t + 0.22);
    };
    beep();
    this.timer = setInterval(beep, 500);
  }

  stop() {
    clearInterval(this.timer);
    this.timer = 0;
  }
}
