// The liquid's colours, shared by the container parts (body, surface), the stream and the
// puddles so that falling, resting and spilled water read as the same liquid. Constants only.

import { Color } from 'three';

export const WATER = new Color(0x1c74d0);
/** What deep water darkens towards. */
export const WATER_DEEP = new Color(0x0a3d80);
export const WATER_SURFACE = new Color(0x4aa6ee);
