// The competition clock: elapsed and remaining robot time, time per phase, whether the
// robot can still be home in time, how the route home was settled, and stall recoveries.
// Everything comes from the arbiter message's "budget" (Agent.budget_status).

const $ = (id) => document.getElementById(id);

function seconds(v) {
  return v === null || v === undefined ? "—" : `${Number(v).toFixed(1)} s`;
}

export function showClock(budget) {
  if (!budget) return;
  $("clock-elapsed").textContent = seconds(budget.elapsed_s);
  $("clock-left").textContent = budget.limit_s === null ? "no limit" : seconds(budget.left_s);
  $("clock-home").textContent = seconds(budget.home_estimate_s);
  const fits = $("clock-fits");
  fits.textContent = budget.fits === null ? "—" : budget.fits ? "yes" : "no";
  fits.dataset.state = budget.fits === null ? "" : budget.fits ? "ok" : "late";
  $("clock-target").textContent = seconds(budget.to_target_s);
  $("clock-proving").textContent = seconds(budget.proving_s);
  $("clock-return").textContent = seconds(budget.return_s);
  $("clock-proof").textContent = budget.proof || "—";
  $("clock-recoveries").textContent = String(budget.recoveries ?? 0);
}

// A new run (after Reset): nothing of the last run's clock holds.
export function clearClock() {
  for (const id of ["clock-elapsed", "clock-left", "clock-home", "clock-fits", "clock-target", "clock-proving",
    "clock-return", "clock-proof"]) $(id).textContent = "—";
  $("clock-fits").dataset.state = "";
  $("clock-recoveries").textContent = "0";
}
