// The playback bar: shown only when the daemon plays a recording (echotwind --play). It shows where
// in the recording the daemon is and sends pause / play, speed and seek to the daemon (the /ws
// "playback" message); what it shows is always the daemon's answer, never its own guess.

const SPEEDS = [1, 2, 5, 10, 60, 'asap'];

function utc(t) {
  if (!Number.isFinite(t)) return '–';
  return new Date(t * 1000).toISOString().replace('T', ' ').slice(0, 19) + 'Z';
}

export class PlaybackBar {
  /// root: the bar element; request(patch) sends {"type":"playback","playback":patch} and
  /// resolves with the daemon's result.
  constructor(root, request) {
    this.root = root;
    this.request = request;
    this.status = null;
    this.dragging = false;
    const $ = (s) => root.querySelector(s);
    this.playBtn = $('#pb-play');
    this.backBtn = $('#pb-back');
    this.fwdBtn = $('#pb-fwd');
    this.speedSel = $('#pb-speed');
    this.slider = $('#pb-pos');
    this.timeEl = $('#pb-time');
    this.fileEl = $('#pb-file');
    for (const s of SPEEDS) {
      const o = document.createElement('option');
      o.value = String(s);
      o.textContent = s === 'asap' ? 'ASAP' : `${s}×`;
      this.speedSel.appendChild(o);
    }
    this.playBtn.addEventListener('click', () => {
      const s = this.status;
      if (!s) return;
      // At the end: play again from the start.
      if (s.ended) this.request({ seek_s: s.start_s, paused: false });
      else this.request({ paused: !s.paused });
    });
    this.backBtn.addEventListener('click', () => this.request({ seek_by_s: -60 }));
    this.fwdBtn.addEventListener('click', () => this.request({ seek_by_s: 60 }));
    this.speedSel.addEventListener('change', () => {
      const v = this.speedSel.value;
      this.request({ speed: v === 'asap' ? 'asap' : Number(v) });
    });
    this.slider.addEventListener('input', () => {
      this.dragging = true;
      if (this.status) this.timeEl.textContent = utc(this.sliderTime());
    });
    this.slider.addEventListener('change', () => {
      this.dragging = false;
      if (this.status) this.request({ seek_s: this.sliderTime() });
    });
  }

  sliderTime() {
    const s = this.status;
    return s.start_s + (Number(this.slider.value) / 1000) * (s.end_s - s.start_s);
  }

  get visible() { return !this.root.classList.contains('hidden'); }

  /// status: the daemon's playback status (hello, state, playback messages), or null when live.
  show(status) {
    this.status = status ?? null;
    this.root.classList.toggle('hidden', !this.status);
    if (!this.status) return;
    const s = this.status;
    this.playBtn.textContent = s.ended ? '↺ AGAIN' : (s.paused ? '▶ PLAY' : '❚❚ PAUSE');
    this.playBtn.title = s.ended ? 'The end of the recording: play it again from the start'
      : (s.paused ? 'Resume the playback' : 'Pause the playback');
    this.playBtn.classList.toggle('on', !s.paused && !s.ended);
    // A speed set elsewhere (the API) that the menu lacks gets an entry of its own.
    if (![...this.speedSel.options].some((o) => o.value === String(s.speed))) {
      const o = document.createElement('option');
      o.value = String(s.speed);
      o.textContent = `${s.speed}×`;
      this.speedSel.appendChild(o);
    }
    this.speedSel.value = String(s.speed);
    this.fileEl.textContent = s.file.split('/').pop();
    this.fileEl.title = `${s.file}: ${s.datagrams} datagrams, ${utc(s.start_s)} … ${utc(s.end_s)}`;
    if (!this.dragging) {
      const span = s.end_s - s.start_s;
      this.slider.value = String(span > 0 ? Math.round(1000 * (s.position_s - s.start_s) / span) : 0);
      this.timeEl.textContent = `${utc(s.position_s)} (${Math.round(s.position_s - s.start_s)} / ${Math.round(span)} s)`;
    }
  }
}
