// Pixel rays: line-parallel twin of Camera::rayAt (core/camera.cpp) on a GpuCamera
// (shaders/shared/peel.h).
#ifndef XIRAY_CAMERA_GLSL
#define XIRAY_CAMERA_GLSL

// The ray through continuous image position (x, y) in pixels (x right, y down); |d| = 1.
void cameraRayAt(GpuCamera camera, float x, float y, out vec3 origin, out vec3 direction) {
  float u = (2.0 * x / float(camera.size.x) - 1.0) * camera.right.w;
  float v = 1.0 - 2.0 * y / float(camera.size.y);
  if (camera.eye.w > 0.5) {
    float halfHeight = 0.5 * camera.up.w;
    origin = camera.eye.xyz + halfHeight * (u * camera.right.xyz + v * camera.up.xyz);
    direction = camera.forward.xyz;
  } else {
    float t = camera.forward.w;
    origin = camera.eye.xyz;
    direction = normalize(camera.forward.xyz + t * (u * camera.right.xyz + v * camera.up.xyz));
  }
}

#endif
