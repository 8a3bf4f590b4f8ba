// The materials of glass and liquid at each quality level (quality.js): transmissive glass and
// water (MeshPhysicalMaterial transmission, thickness, ior, attenuation) at the high level,
// blended ones below it; liquid that darkens with its depth below the surface at every level.
// Makes materials only: which object wears which is container-part.js's business.

import * as THREE from 'three';
import { WATER, WATER_DEEP, WATER_SURFACE } from './palette.js';

const GLASS_IOR = 1.5;
const WATER_IOR = 1.33;
/** Distance (m) over which light in water falls to the attenuation colour (high level). */
const WATER_ATTENUATION_M = 0.05;
/**
 * What light in water tends to over WATER_ATTENUATION_M: a clear blue, on the green side,
 * because the filmic tone mapping turns a deep saturated blue violet.
 */
const WATER_ABSORBED = new THREE.Color(0x22a6e6);
/** Depth below the surface (m) at which the water is most of the way to WATER_DEEP. */
const DEPTH_SCALE_M = 0.09;
/** How far towards WATER_DEEP the deepest water goes. */
const DEPTH_DARKENING = 0.55;

/**
 * A container's glass. High: transmissive (refracts what is behind it) and blended at
 * `opacity` over the liquid drawn before it, with a clear coat for the glint; lower levels: a
 * faint blended film whose grazing reflections outline it. Double-sided, writes no depth.
 */
export function makeGlassMaterial(settings, movable) {
  const color = movable ? 0xf6fbff : 0xeef4f8;
  if (settings.transmission) {
    return new THREE.MeshPhysicalMaterial({
      color,
      metalness: 0,
      roughness: 0.03,
      transmission: 1,
      thickness: 0.004,
      ior: GLASS_IOR,
      attenuationColor: new THREE.Color(0xdcefea),
      attenuationDistance: 0.3,
      specularIntensity: 1,
      clearcoat: 1,
      clearcoatRoughness: 0.02,
      envMapIntensity: 1.6,
      transparent: true,
      opacity: 0.6,
      side: THREE.DoubleSide,
      depthWrite: false,
    });
  }
  const shared = { color, metalness: 0, roughness: 0.04, transparent: true, opacity: 0.2, side: THREE.DoubleSide, depthWrite: false, envMapIntensity: 1.8 };
  return settings.physical
    ? new THREE.MeshPhysicalMaterial({ ...shared, ior: GLASS_IOR, specularIntensity: 1, clearcoat: 1, clearcoatRoughness: 0.03 })
    : new THREE.MeshStandardMaterial(shared);
}

/** The rim round a glass's mouth: a bright, nearly opaque bead that reads as the glass's lip. */
export function makeRimMaterial(settings, movable) {
  const shared = { color: movable ? 0xffffff : 0xf1f5f8, metalness: 0, roughness: 0.08, transparent: true, opacity: 0.85, envMapIntensity: 2 };
  return settings.physical
    ? new THREE.MeshPhysicalMaterial({ ...shared, clearcoat: 1, clearcoatRoughness: 0.02, specularIntensity: 1 })
    : new THREE.MeshStandardMaterial(shared);
}

/**
 * The liquid's body, clipped at its level by `clipPlane` (a world plane whose normal points
 * down, so that its distance to a point below the surface is that point's depth). High:
 * transmissive water whose colour deepens over `thickness` (m, about the body's width);
 * lower: blended water. Every level darkens the water with depth below the surface.
 */
export function makeLiquidMaterial(settings, clipPlane, thickness) {
  const material = settings.transmission
    ? new THREE.MeshPhysicalMaterial({
        color: 0xb4e4ff,
        metalness: 0,
        roughness: 0.04,
        transmission: 1,
        thickness,
        ior: WATER_IOR,
        attenuationColor: WATER_ABSORBED,
        attenuationDistance: WATER_ATTENUATION_M,
        specularIntensity: 1,
        side: THREE.DoubleSide,
        clippingPlanes: [clipPlane],
      })
    : liquidBlended(settings, { color: WATER, opacity: 0.82, clippingPlanes: [clipPlane] });
  darkenWithDepth(material, clipPlane);
  return material;
}

/** The liquid's surface (its polygon as a fan): lighter than the body, with a sharp glint. */
export function makeSurfaceMaterial(settings) {
  const offset = { polygonOffset: true, polygonOffsetFactor: -1, polygonOffsetUnits: -1 };
  if (settings.transmission) {
    return new THREE.MeshPhysicalMaterial({
      color: 0xeaf6ff,
      metalness: 0,
      roughness: 0.02,
      transmission: 1,
      thickness: 0.01,
      ior: WATER_IOR,
      attenuationColor: WATER_SURFACE,
      attenuationDistance: WATER_ATTENUATION_M,
      specularIntensity: 1,
      clearcoat: 1,
      side: THREE.DoubleSide,
      ...offset,
    });
  }
  return liquidBlended(settings, { color: WATER_SURFACE, opacity: 0.9, ...offset });
}

function liquidBlended(settings, params) {
  const shared = { metalness: 0, roughness: 0.08, side: THREE.DoubleSide, transparent: true, ...params };
  return settings.physical ? new THREE.MeshPhysicalMaterial({ ...shared, clearcoat: 0.8, ior: WATER_IOR }) : new THREE.MeshStandardMaterial(shared);
}

/**
 * Mixes the water's colour towards WATER_DEEP with depth below the plane `surface` (its
 * distance to a fragment, positive below a downward-facing plane), in the fragment shader. The
 * uniform holds the plane object itself, so the shader sees where the plane is each frame.
 */
function darkenWithDepth(material, surface) {
  const uniforms = {
    uSurfaceNormal: { value: surface.normal },
    uSurfaceConstant: { value: 0 },
    uDeep: { value: WATER_DEEP },
  };
  material.userData.depthUniforms = uniforms;
  material.userData.surfacePlane = surface;
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    shader.vertexShader = shader.vertexShader
      .replace('#include <common>', '#include <common>\nvarying vec3 vLiquidWorld;')
      .replace('#include <project_vertex>', '#include <project_vertex>\nvLiquidWorld = (modelMatrix * vec4(transformed, 1.0)).xyz;');
    shader.fragmentShader = shader.fragmentShader
      .replace(
        '#include <common>',
        '#include <common>\nvarying vec3 vLiquidWorld;\nuniform vec3 uSurfaceNormal;\nuniform float uSurfaceConstant;\nuniform vec3 uDeep;',
      )
      .replace(
        '#include <color_fragment>',
        `#include <color_fragment>
        float liquidDepth = max(dot(uSurfaceNormal, vLiquidWorld) + uSurfaceConstant, 0.0);
        diffuseColor.rgb = mix(diffuseColor.rgb, uDeep, ${DEPTH_DARKENING.toFixed(3)} * (1.0 - exp(-liquidDepth / ${DEPTH_SCALE_M.toFixed(3)})));`,
      );
  };
  material.customProgramCacheKey = () => 'liquid-depth';
}

/** Each display frame: the depth uniforms follow the clip plane (it moves with the pose). */
export function followSurface(material) {
  const u = material.userData.depthUniforms;
  if (u) u.uSurfaceConstant.value = material.userData.surfacePlane.constant;
}

/** Whether a material refracts (for the test snapshot: which quality draws what). */
export function isTransmissive(material) {
  return (material.transmission ?? 0) > 0;
}
