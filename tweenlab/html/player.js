// The render page's player: play/pause, frame step, slider, frames per second.
(function () {
  var sequence = tweenlab.data("sequence");
  var frames = sequence.frames;
  var screen = document.getElementById("screen");
  var slider = document.getElementById("frame");
  var label = document.getElementById("frame-label");
  var play = document.getElementById("play");
  var fps = document.getElementById("fps");
  var state = { frame: 0, timer: null };

  function show(index) {
    state.frame = (index % frames.length + frames.length) % frames.length;
    var frame = frames[state.frame];
    screen.setAttribute("src", frame.src);
    screen.alt = "frame " + state.frame + " of the sequence " + sequence.title + ", t = " + frame.time +
      (frame.is_key ? " (a key)" : "");
    slider.value = state.frame;
    label.textContent = "frame " + state.frame + " of " + (frames.length - 1) + ", t = " + frame.time +
      (frame.is_key ? " (key)" : "");
  }

  function rate() {
    var value = Number(fps.value);
    return value > 0 && isFinite(value) ? value : sequence.fps;
  }

  function stop() {
    clearInterval(state.timer);
    state.timer = null;
    play.textContent = "play";
    play.setAttribute("aria-pressed", "false");
  }

  function start() {
    stop();
    state.timer = setInterval(function () { show(state.frame + 1); }, 1000 / rate());
    play.textContent = "pause";
    play.setAttribute("aria-pressed", "true");
  }

  play.addEventListener("click", function () { if (state.timer) stop(); else start(); });
  fps.addEventListener("change", function () { if (state.timer) start(); });
  slider.addEventListener("input", function () { stop(); show(Number(slider.value)); });
  document.getElementById("previous").addEventListener("click", function () { stop(); show(state.frame - 1); });
  document.getElementById("next").addEventListener("click", function () { stop(); show(state.frame + 1); });
  document.addEventListener("keydown", function (event) {
    if (tweenlab.typing(event) && event.target !== slider) return;
    if (event.key === " " && event.target.tagName === "BUTTON") return;  // the button's own click handles it
    if (event.key === " ") { if (state.timer) stop(); else start(); }
    else if (event.key === "ArrowLeft") { stop(); show(state.frame - 1); }
    else if (event.key === "ArrowRight") { stop(); show(state.frame + 1); }
    else return;
    event.preventDefault();
  });
  tweenlab.player = { show: show, state: state };
  show(0);
})();
