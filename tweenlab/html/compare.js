// The compare page: per group, a before/after divider between any two pictures, with zoom.
(function () {
  var page = tweenlab.data("page-data");
  var groups = {};
  page.groups.forEach(function (group) { groups[group.id] = group; });

  document.querySelectorAll(".pair").forEach(function (pair) {
    var group = groups[pair.getAttribute("data-group")];
    var width = Number(pair.getAttribute("data-width"));
    var box = pair.querySelector(".divider");
    var before = box.querySelector("img.before");
    var after = box.querySelector("img.after");
    var left = pair.querySelector("select.left");
    var right = pair.querySelector("select.right");
    var zoom = pair.querySelector("select.zoom");
    var split = pair.querySelector("input.split");

    function show() {
      var a = group.options[Number(left.value)], b = group.options[Number(right.value)];
      before.setAttribute("src", a.src);
      after.setAttribute("src", b.src);
      before.alt = a.caption + ": the crop, left of the divider";
      after.alt = b.caption + ": the same crop, right of the divider";
      box.querySelector(".side.left").textContent = a.label;
      box.querySelector(".side.right").textContent = b.label;
      var size = width * Number(zoom.value) + "px";
      box.style.width = size;
      pair.querySelector(".viewer").style.width = size;
      before.style.width = size;
      box.style.setProperty("--split", split.value + "%");
    }

    function drag(event) {
      var rect = box.getBoundingClientRect();
      var percent = Math.round((event.clientX - rect.left) / rect.width * 100);
      split.value = Math.max(0, Math.min(100, percent));
      show();
    }

    box.addEventListener("pointerdown", function (event) {
      box.setPointerCapture(event.pointerId);
      drag(event);
    });
    box.addEventListener("pointermove", function (event) {
      if (box.hasPointerCapture(event.pointerId)) drag(event);
    });
    [left, right, zoom].forEach(function (control) { control.addEventListener("change", show); });
    split.addEventListener("input", show);
    show();
  });
})();
