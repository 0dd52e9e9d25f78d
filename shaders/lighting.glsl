// Fixed-function OpenGL lighting with the course's conventions: lights have white diffuse
// and specular and no ambient term, a global ambient multiplies the material's ambient,
// no attenuation, infinite viewer (half vector with (0, 0, 1)), spot exponent 0.
//
// ``base`` is the part no light changes: emissive + global ambient * material ambient.

// The scene's light count, fixed when the pipeline is made: a loop of known length is
// unrolled (per-fragment lighting of test_4_6 went from 6.4 to 5.5 ms on lavapipe).
layout(constant_id = 0) const uint LIGHT_COUNT = 0u;

vec3 shade(vec3 P, vec3 N, vec3 base, vec3 diffuse, vec3 specular, float shininess) {
    vec3 colour = base;
    for (uint i = 0u; i < LIGHT_COUNT; ++i) {
        Light l = lights[i];
        vec3 L;
        if (l.position.w == 0.0) {
            L = normalize(l.position.xyz);
        } else {
            L = normalize(l.position.xyz - P);
            if (l.direction.w > -1.5 && dot(-L, normalize(l.direction.xyz)) < l.direction.w) {
                continue;   // outside the spot's cone: a hard edge, as with exponent 0
            }
        }
        float nl = dot(N, L);
        if (nl <= 0.0) {
            continue;
        }
        colour += nl * diffuse;
        float nh = max(dot(N, normalize(L + vec3(0.0, 0.0, 1.0))), 0.0);
        colour += (shininess > 0.0 ? pow(nh, shininess) : 1.0) * specular;
    }
    return colour;
}

vec3 unlit_part(Material m) {
    return m.emissive.rgb + frame.global_ambient.rgb * m.ambient.rgb;
}
