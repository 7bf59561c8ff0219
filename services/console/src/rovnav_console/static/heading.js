// Headings as an operator reads them: 0-360 deg, clockwise from north. The estimator's yaw is
// unwrapped (continuous, 3123 deg after many turns), which no one can steer by.

const DEG = 180 / Math.PI;

export function headingDeg(yawRad) {
  if (!Number.isFinite(yawRad)) return NaN;
  return ((yawRad * DEG) % 360 + 360) % 360;
}

// "007°", "359.4°": rounding never shows 360.
export function headingText(yawRad, digits = 0) {
  const d = headingDeg(yawRad);
  if (!Number.isFinite(d)) return "---°";
  let text = d.toFixed(digits);
  if (Number(text) >= 360) text = (0).toFixed(digits);
  return `${text.padStart(digits ? 4 + digits : 3, "0")}°`;
}
