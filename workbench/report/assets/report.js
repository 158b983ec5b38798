/* Slip workbench report behaviour: sortable tables, client-side CSV, figure export, nav highlight.
 * Vanilla JS, no network: everything works from a file:// URL. */
(function () {
  "use strict";

  /* ---- tables: click a header to sort (numeric-aware), click again to reverse ---- */
  function cellKey(td) {
    // data-value holds the full-precision number; the shown text is rounded to `decimals`.
    return td.hasAttribute("data-value") ? td.getAttribute("data-value") : td.textContent;
  }
  function isNumber(s) {
    return s.trim() !== "" && !isNaN(Number(s));
  }
  function sortTable(table, col, th) {
    var tbody = table.tBodies[0];
    if (!tbody) return;
    var rows = Array.prototype.slice.call(tbody.rows);
    var keys = rows.map(function (r) { return r.cells[col] ? cellKey(r.cells[col]) : ""; });
    var filled = keys.filter(function (k) { return k.trim() !== ""; });
    var numeric = filled.length > 0 && filled.every(isNumber);
    var dir = th.getAttribute("aria-sort") === "ascending" ? "descending" : "ascending";
    var sign = dir === "ascending" ? 1 : -1;
    var collator = new Intl.Collator(undefined, { numeric: true, sensitivity: "base" });
    var order = rows.map(function (r, i) { return i; });
    order.sort(function (a, b) {
      var ka = keys[a], kb = keys[b];
      var ea = ka.trim() === "", eb = kb.trim() === "";
      if (ea || eb) return ea === eb ? a - b : (ea ? 1 : -1); // empty cells last, either direction
      var c = numeric ? Number(ka) - Number(kb) : collator.compare(ka, kb);
      return c === 0 ? a - b : sign * c; // stable
    });
    var frag = document.createDocumentFragment();
    order.forEach(function (i) { frag.appendChild(rows[i]); });
    tbody.appendChild(frag);
    Array.prototype.forEach.call(table.tHead.rows[0].cells, function (h) { h.setAttribute("aria-sort", "none"); });
    th.setAttribute("aria-sort", dir);
  }

  /* ---- CSV built from the table's full-precision data (RFC 4180 quoting) ---- */
  function csvField(s, numericCell) {
    // Spreadsheets run text cells starting with = + - @ as formulas: prefix a quote (OWASP).
    if (!numericCell && /^[=+\-@\t\r]/.test(s)) s = "'" + s;
    return /[",\r\n]/.test(s) ? '"' + s.replace(/"/g, '""') + '"' : s;
  }
  function tableCsv(table) {
    var lines = [];
    var head = Array.prototype.map.call(table.tHead.rows[0].cells, function (th) {
      return csvField(th.getAttribute("data-name") || th.textContent, false);
    });
    lines.push(head.join(","));
    Array.prototype.forEach.call(table.tBodies[0].rows, function (r) {
      lines.push(Array.prototype.map.call(r.cells, function (td) {
        return csvField(cellKey(td), td.hasAttribute("data-value"));
      }).join(","));
    });
    return lines.join("\r\n") + "\r\n";
  }
  function download(name, blob) {
    var a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.appendChild(a);
    a.click();
    setTimeout(function () { URL.revokeObjectURL(a.href); a.remove(); }, 1000);
  }
  window.wbTableCsv = tableCsv; // for tests and the console

  /* ---- navigation: highlight the section in view and the one clicked ---- */
  function setActive(links, id) {
    links.forEach(function (a) { a.classList.toggle("active", a.getAttribute("href") === "#" + id); });
  }

  /* ---- figures: draw those in view now, the rest one by one after load or when scrolled to ---- */
  var drawn = {};
  function draw(id) {
    if (drawn[id] || !window.WB_PLOTS || !window.Plotly) return;
    var host = document.getElementById(id);
    if (host && host.closest("details:not([open])")) return; // folded: drawn when its section opens
    var entry = window.WB_PLOTS.filter(function (e) { return e[0] === id; })[0];
    if (!entry) return;
    drawn[id] = true;
    entry[1]();
  }
  window.wbDrawFigure = draw; // export buttons and tests draw a figure on demand
  function queued() { return (window.WB_PLOTS || []).map(function (e) { return e[0]; }); }
  function drawNear() {
    // the figures in (or just below) the first screen, before the page counts as loaded
    queued().filter(function (id) {
      var el = document.getElementById(id);
      if (!el) return false;
      var r = el.getBoundingClientRect();
      return r.top < window.innerHeight * 1.5 && r.bottom > -window.innerHeight * 0.5;
    }).forEach(draw);
  }
  function drawPlots() {
    var queue = queued();
    drawNear();
    if ("IntersectionObserver" in window) {
      var io = new IntersectionObserver(function (entries) {
        entries.forEach(function (e) { if (e.isIntersecting) { draw(e.target.id); io.unobserve(e.target); } });
      }, { rootMargin: "400px 0px" });
      queue.forEach(function (id) { var el = document.getElementById(id); if (el && !drawn[id]) io.observe(el); });
    }
    var rest = queue.filter(function (id) { return !drawn[id]; });
    (function next() {
      while (rest.length && drawn[rest[0]]) rest.shift();
      if (!rest.length) return;
      draw(rest.shift());
      setTimeout(next, 15);
    })();
  }
  window.addEventListener("load", function () { setTimeout(drawPlots, 0); setTimeout(flagWide, 0); });

  /* ---- folded sections: open on navigation; draw their figures and flag wide tables when opened ---- */
  function openSection(id) {
    var sec = id && document.getElementById(id);
    var det = sec && sec.querySelector("details.wb-fold");
    if (det && !det.open) det.open = true;
  }
  window.wbOpenSection = openSection;
  function flagWide() {
    document.querySelectorAll(".wb-table-wrap").forEach(function (wrap) {
      if (wrap.closest("details:not([open])") || wrap.scrollWidth <= wrap.clientWidth + 1) return;
      var prev = wrap.previousElementSibling;
      if (prev && prev.classList.contains("wb-scroll-note")) return;
      var p = document.createElement("p");
      p.className = "wb-scroll-note";
      p.textContent = "This table is wider than the page: scroll it sideways.";
      wrap.parentNode.insertBefore(p, wrap);
    });
  }
  window.wbFlagWide = flagWide;
  function onToggle(det) {
    if (!det.open) return;
    det.querySelectorAll(".plotly-graph-div").forEach(function (gd) {
      if (!drawn[gd.id]) draw(gd.id); else if (window.Plotly) window.Plotly.Plots.resize(gd);
    });
    flagWide();
  }
  window.addEventListener("beforeprint", function () {
    document.querySelectorAll("details.wb-fold, details.wb-rest").forEach(function (d) { d.open = true; });
  });

  document.addEventListener("DOMContentLoaded", function () {
    drawNear();
    document.querySelectorAll("table.wb-sortable").forEach(function (table) {
      if (!table.tHead) return;
      Array.prototype.forEach.call(table.tHead.rows[0].cells, function (th, col) {
        th.addEventListener("click", function () { sortTable(table, col, th); });
        th.addEventListener("keydown", function (e) {
          if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sortTable(table, col, th); }
        });
      });
    });
    document.querySelectorAll("button.wb-csv").forEach(function (btn) {
      btn.addEventListener("click", function () {
        var table = document.getElementById(btn.getAttribute("data-table"));
        if (table) download(btn.getAttribute("data-filename"), new Blob([tableCsv(table)], { type: "text/csv" }));
      });
    });
    document.querySelectorAll("button.wb-img").forEach(function (btn) {
      btn.addEventListener("click", function () {
        var gd = document.getElementById(btn.getAttribute("data-figure"));
        draw(btn.getAttribute("data-figure"));
        if (gd && window.Plotly) {
          window.Plotly.downloadImage(gd, { format: btn.getAttribute("data-format"),
                                            filename: btn.getAttribute("data-filename") });
        }
      });
    });
    if (!window.Plotly) {
      // plotly.min.js sits next to the study folders; say so instead of showing empty boxes.
      document.querySelectorAll(".wb-plot").forEach(function (box) {
        var p = document.createElement("p");
        p.className = "wb-noplotly";
        p.textContent = "Figure not shown: ../plotly.min.js was not found next to this report's folder.";
        box.prepend(p);
      });
    }

    document.querySelectorAll("details.wb-fold, details.wb-rest").forEach(function (det) {
      det.addEventListener("toggle", function () { onToggle(det); });
    });
    document.querySelectorAll("button.wb-more").forEach(function (btn) {
      var label = btn.textContent;
      btn.addEventListener("click", function () {
        var table = document.getElementById(btn.getAttribute("data-table"));
        if (!table) return;
        var capped = table.classList.toggle("wb-capped");
        btn.textContent = capped ? label : "show the first 20 rows";
        btn.setAttribute("aria-expanded", capped ? "false" : "true");
      });
    });
    document.querySelectorAll("button.wb-fold-all").forEach(function (btn) {
      btn.addEventListener("click", function () {
        var open = btn.getAttribute("data-open") !== "true";
        document.querySelectorAll("details.wb-fold").forEach(function (d) { d.open = open; });
        btn.setAttribute("data-open", open ? "true" : "false");
        btn.textContent = open ? "fold all" : "unfold all";
      });
    });

    var links = Array.prototype.slice.call(document.querySelectorAll(".wb-nav ul a"));
    links.forEach(function (a) {
      a.addEventListener("click", function () {
        openSection(a.getAttribute("href").slice(1));
        setActive(links, a.getAttribute("href").slice(1));
      });
    });
    if (location.hash) openSection(location.hash.slice(1));
    if ("IntersectionObserver" in window) {
      var visible = {};
      var observer = new IntersectionObserver(function (entries) {
        entries.forEach(function (e) { visible[e.target.id] = e.isIntersecting ? e.intersectionRect.top : null; });
        var best = null;
        document.querySelectorAll("section.wb-section").forEach(function (s) {
          if (best === null && visible[s.id] !== null && visible[s.id] !== undefined) best = s.id;
        });
        if (best) setActive(links, best);
      }, { rootMargin: "-60px 0px -55% 0px" });
      document.querySelectorAll("section.wb-section").forEach(function (s) { observer.observe(s); });
    }
    if (location.hash) setActive(links, location.hash.slice(1));
  });
})();
