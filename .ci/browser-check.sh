#!/usr/bin/env bash
# The HTML design reports of `thesis`, `calibrated` and `chains`, and the
# page of a comparison (`deltatol compare … --html`), in a real
# browser (Debian's headless Chromium): each page must load with no console
# message, no failed request and no request at all beyond the page itself,
# every figure must have a box of some size with marks in it, and a
# screenshot of each page is kept in target/browser-check/ to look at.
#
#   .ci/browser-check.sh [DELTATOL]     (default ./target/release/deltatol)
#
# Exits non-zero on a console error or message, a failed or any request,
# or an empty figure.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-./target/release/deltatol}
out=target/browser-check
mkdir -p "$out"

browser=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$browser" ] && command -v apt-get >/dev/null 2>&1; then
  echo "-- installing chromium (Debian's package)"
  sudo=""
  [ "$(id -u)" = 0 ] || sudo="sudo -n"
  timeout 600 $sudo apt-get update -qq >/dev/null 2>&1 || true
  DEBIAN_FRONTEND=noninteractive timeout 900 $sudo apt-get install -y -qq chromium >/dev/null 2>&1 || true
  browser=$(command -v chromium || true)
fi
if [ -z "$browser" ]; then
  echo "browser check: chromium is not installed and cannot be (apt-get install chromium)" >&2
  exit 1
fi

# the same flags every time: nothing from the network, a fresh profile
run_browser() {
  local profile
  profile=$(mktemp -d)
  timeout 180 "$browser" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --disable-default-apps --disable-extensions --user-data-dir="$profile" \
    --enable-logging=stderr --v=0 --hide-scrollbars "$@"
  local code=$?
  rm -rf "$profile"
  return $code
}

# A probe put first in <head>: it records errors (also of resources that
# fail to load, which reach a capturing listener), console.error and
# console.warn, every resource the page requested, and each figure's box
# and number of marks, and whether clicking a column of the configurations
# table sorts it (up, then down), into a <pre id="probe"> that --dump-dom
# prints.
probe='<script>(function(){var errs=[];
window.addEventListener("error",function(e){errs.push("error: "+(e.message||(e.target&&(e.target.src||e.target.href))||"?"));},true);
["error","warn"].forEach(function(k){var f=console[k];console[k]=function(){errs.push(k+": "+Array.prototype.join.call(arguments," "));return f.apply(console,arguments);};});
window.addEventListener("load",function(){var bad=[],figs=document.querySelectorAll("figure svg");
Array.prototype.forEach.call(figs,function(s){var r=s.getBoundingClientRect();var marks=s.querySelectorAll("rect,path,circle,line,polyline").length;
if(!(r.width>=100&&r.height>=40&&marks>0)){bad.push((s.parentNode.id||"?")+" "+Math.round(r.width)+"x"+Math.round(r.height)+" marks "+marks);}});
var sorted=null,t=document.querySelector("table.configs");
if(t&&t.tHead&&t.tBodies[0].rows.length>1){var ths=t.tHead.rows[0].cells,col=3;var key=function(){return Array.prototype.map.call(t.tBodies[0].rows,function(r){var v=r.cells[col].getAttribute("data-v");return v===null||v===""?Infinity:parseFloat(v);});};
ths[col].click();var up=key();ths[col].click();var down=key();sorted=up.every(function(v,i){return i===0||up[i-1]<=v;})&&down.every(function(v,i){return i===0||down[i-1]>=v;});}
var res=performance.getEntriesByType("resource").map(function(e){return e.name;});
var p=document.createElement("pre");p.id="probe";p.textContent="PROBE "+JSON.stringify({figures:figs.length,bad:bad,errors:errs,resources:res,sorted:sorted});document.body.appendChild(p);});})();</script>'

status=0
for preset in thesis calibrated chains compare; do
  page="$out/$preset.html"
  if [ "$preset" = compare ]; then
    # the page of `deltatol compare` (two configurations of thesis, with the map)
    "$bin" compare thesis thesis --config '(1)' --config a --map --html "$page" --quiet
  else
    "$bin" report "$preset" --html "$page" --quiet
  fi
  probed="$out/$preset.probed.html"
  python3 - "$page" "$probed" "$probe" <<'PY'
import sys
page, probed, probe = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(page, encoding="utf-8").read()
assert "<head>" in text, "no <head>"
open(probed, "w", encoding="utf-8").write(text.replace("<head>", "<head>" + probe, 1))
PY
  url="file://$PWD/$probed"
  run_browser --virtual-time-budget=10000 --dump-dom "$url" >"$out/$preset.dom" 2>"$out/$preset.log" || true
  run_browser --window-size=1100,3000 --screenshot="$PWD/$out/$preset.png" "file://$PWD/$page" \
    >/dev/null 2>>"$out/$preset.log" || true
  if ! python3 - "$preset" "$out/$preset.dom" "$out/$preset.log" "$out/$preset.png" <<'PY'
import json, re, sys, os
preset, dom, log, png = sys.argv[1:5]
text = open(dom, encoding="utf-8", errors="replace").read()
m = re.search(r"PROBE (\{.*?\})</pre>", text, re.S)
problems = []
if not m:
    problems.append("the page did not finish loading (no probe result in the DOM)")
else:
    import html
    r = json.loads(html.unescape(m.group(1)))
    if r["figures"] == 0:
        problems.append("no figure")
    problems += ["empty figure: " + b for b in r["bad"]]
    problems += ["console: " + e for e in r["errors"]]
    problems += ["request: " + u for u in r["resources"]]
    # the comparison's page has no configurations table to sort
    if preset != "compare" and r.get("sorted") is not True:
        problems.append("the configurations table does not sort by a clicked column")
# the browser's own log: messages the page sent to the console, and
# failed loads (its dbus and GPU chatter is not about the page)
for line in open(log, encoding="utf-8", errors="replace"):
    if ":CONSOLE" in line or "net::ERR_" in line:
        problems.append("log: " + line.strip()[:300])
if not (os.path.exists(png) and os.path.getsize(png) > 10000):
    problems.append("no screenshot")
if problems:
    print(f"browser check {preset}: FAILED", file=sys.stderr)
    for p in problems:
        print("  " + p, file=sys.stderr)
    sys.exit(1)
sorts = "" if preset == "compare" else ", the table sorts"
print(f"   {preset}: {r['figures']} figures with boxes, no console message, no request{sorts}; screenshot {png}")
PY
  then
    status=1
  fi
done
exit $status
